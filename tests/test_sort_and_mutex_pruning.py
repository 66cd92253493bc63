"""Kept literals that a problem's sorts and mutual exclusions make redundant: dropped before
planning, and the pruned model still allows exactly what the whole one allows.

The world is a small IPC depot, untyped as the IPC writes it (``truck(x)``, ``place(y)``).
The safe model is what completion gives on exhaustive data: each true action with every
literal over its parameters, of either sign, that held in every reachable state where it
applied (``learners.completion`` keeps these when no failure rules them out). That is
depot's 497 literals in miniature.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections import deque

from ltl2pddl.core.invariants import without_implied
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.mutexes import invariants
from ltl2pddl.core.rules import LiftedAtom, Literal, Rule
from ltl2pddl.core.symbols import Atom, State, Universe
from ltl2pddl.io.pddl_reader import (
    initial_state_from_up,
    model_from_up,
    read_pddl_text,
    universe_from_up,
)

DOMAIN = """
(define (domain depot)
 (:predicates (at ?x ?y) (on ?x ?y) (in ?x ?y) (lifting ?x ?y) (available ?x) (clear ?x)
   (place ?x) (locatable ?x) (depot ?x) (distributor ?x) (truck ?x) (hoist ?x)
   (surface ?x) (pallet ?x) (crate ?x))
 (:action drive :parameters (?x ?y ?z)
  :precondition (and (truck ?x) (place ?y) (place ?z) (at ?x ?y))
  :effect (and (at ?x ?z) (not (at ?x ?y))))
 (:action lift :parameters (?x ?y ?z ?p)
  :precondition (and (hoist ?x) (crate ?y) (surface ?z) (place ?p) (at ?x ?p)
                     (available ?x) (at ?y ?p) (on ?y ?z) (clear ?y))
  :effect (and (lifting ?x ?y) (clear ?z) (not (at ?y ?p)) (not (clear ?y))
               (not (available ?x)) (not (on ?y ?z))))
 (:action drop :parameters (?x ?y ?z ?p)
  :precondition (and (hoist ?x) (crate ?y) (surface ?z) (place ?p) (at ?x ?p) (at ?z ?p)
                     (clear ?z) (lifting ?x ?y))
  :effect (and (available ?x) (at ?y ?p) (clear ?y) (on ?y ?z) (not (lifting ?x ?y))
               (not (clear ?z))))
 (:action load :parameters (?x ?y ?z ?p)
  :precondition (and (hoist ?x) (crate ?y) (truck ?z) (place ?p) (at ?x ?p) (at ?z ?p)
                     (lifting ?x ?y))
  :effect (and (in ?y ?z) (available ?x) (not (lifting ?x ?y))))
 (:action unload :parameters (?x ?y ?z ?p)
  :precondition (and (hoist ?x) (crate ?y) (truck ?z) (place ?p) (at ?x ?p) (at ?z ?p)
                     (available ?x) (in ?y ?z))
  :effect (and (lifting ?x ?y) (not (in ?y ?z)) (not (available ?x)))))
"""

PROBLEM = """
(define (problem mini) (:domain depot)
 (:objects depot0 distributor0 truck0 truck1 pallet0 pallet1 crate0 crate1 hoist0 hoist1)
 (:init (place depot0) (depot depot0) (place distributor0) (distributor distributor0)
   (truck truck0) (locatable truck0) (at truck0 depot0)
   (truck truck1) (locatable truck1) (at truck1 distributor0)
   (pallet pallet0) (surface pallet0) (locatable pallet0) (at pallet0 depot0)
   (pallet pallet1) (surface pallet1) (locatable pallet1) (at pallet1 distributor0)
   (crate crate0) (surface crate0) (locatable crate0) (at crate0 depot0) (on crate0 pallet0)
   (crate crate1) (surface crate1) (locatable crate1) (at crate1 depot0) (on crate1 crate0)
   (clear crate1) (clear pallet1)
   (hoist hoist0) (locatable hoist0) (at hoist0 depot0) (available hoist0)
   (hoist hoist1) (locatable hoist1) (at hoist1 distributor0) (available hoist1))
 (:goal (and (on crate0 pallet1))))
"""


def _world() -> tuple[LearnedModel, Universe, State]:
    problem = read_pddl_text(DOMAIN, PROBLEM, "mini depot")
    return model_from_up(problem), universe_from_up(problem), initial_state_from_up(problem)


def _reachable(model: LearnedModel, universe: Universe, start: State) -> dict[State, dict]:
    """Every reachable state and its applicable actions with their successors."""
    seen: dict[State, dict] = {}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        if state in seen:
            continue
        moves = {a: model.predict(state, a, universe)
                 for a in model.applicable_actions(state, universe)}
        seen[state] = moves
        queue.extend(s for s in moves.values() if s not in seen)
    return seen


def _safe(true: LearnedModel, universe: Universe, start: State) -> LearnedModel:
    """Each rule with every literal over its parameters that held wherever it applied."""
    reachable = _reachable(true, universe, start)
    rules = []
    for rule in true.rules:
        params = [v for v, _ in rule.parameters]
        candidates = [Literal(LiftedAtom(p.name, args), sign)
                      for p in true.signature.predicates
                      for args in itertools.product(params, repeat=len(p.types))
                      for sign in (True, False)]
        held = set(candidates)
        for state, moves in reachable.items():
            for action in moves:
                if action.operator != rule.operator:
                    continue
                binding = dict(zip(params, action.args, strict=True))
                held = {lit for lit in held
                        if (lit.atom.ground(binding) in state) == lit.positive}
        kept = tuple(sorted(held - set(rule.precondition)))
        rules.append(dataclasses.replace(rule, precondition=rule.precondition + kept,
                                         kept_for_safety=kept))
    return dataclasses.replace(true, rules=tuple(rules))


def _literal(text: str) -> Literal:
    positive = not text.startswith("¬")
    name, args = text.lstrip("¬").rstrip(")").split("(")
    return Literal(LiftedAtom(name, tuple(args.split(","))), positive)


def _rule(model: LearnedModel, name: str) -> Rule:
    return next(r for r in model.rules if r.name == name)


def _literals(model: LearnedModel) -> int:
    return sum(len(r.precondition) for r in model.rules)


def test_sorts_and_mutexes_leave_depot_near_its_true_preconditions() -> None:
    true, universe, start = _world()
    safe = _safe(true, universe, start)
    pruned = without_implied(safe, start)
    assert _literals(true) == 36
    assert _literals(safe) > 400  # the safe model's price, as the learner pays it
    assert _literals(pruned) <= 50
    # what is left is the true domain: a truck is never a hoist, nothing is ever at a
    # truck, an available hoist lifts nothing, a clear surface has nothing on it, ...
    for rule in pruned.rules:
        extra = set(rule.precondition) - set(_rule(true, rule.name).precondition)
        # ... but for lift's at(z,p): the support is where the crate is, which takes an
        # invariant over three atoms (on, at, at) that neither kind can state
        assert extra == ({_literal("at(z,p)")} if rule.name == "lift" else set()), rule.name
    assert _literals(pruned) == _literals(true) + 1


def test_the_pruned_model_allows_exactly_what_the_safe_one_allows() -> None:
    true, universe, start = _world()
    safe = _safe(true, universe, start)
    pruned = without_implied(safe, start)
    whole = _reachable(safe, universe, start)
    assert len(whole) > 100  # 144 states
    for state, moves in whole.items():
        assert {a: pruned.predict(state, a, universe)
                for a in pruned.applicable_actions(state, universe)} == moves


def test_a_start_that_breaks_an_exclusion_proves_nothing_with_it() -> None:
    true, universe, start = _world()
    safe = _safe(true, universe, start)
    # hoist1 both available and lifting a crate: "available or lifting" is not invariant
    odd = frozenset(start | {Atom("lifting", ("hoist1", "crate1"))})
    found = {str(inv) for inv in invariants(safe, odd)}
    assert "at most one of {available(v0), lifting(v0,*)}" not in found
    assert "at most one of {available(v0), lifting(v0,*)}" in {
        str(inv) for inv in invariants(safe, start)}
    lift = set(_rule(without_implied(safe, odd), "lift").precondition)
    assert _literal("¬lifting(x,y)") in lift
