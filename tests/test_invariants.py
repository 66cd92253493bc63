"""Kept-for-safety conditions the model's own invariants imply: dropped for planning, and
only when the invariant is proven from the start state.

A corridor walker whose safe rule keeps ``Visited(X)`` beside ``At(X)``: every step that
makes ``At(Y)`` true makes ``Visited(Y)`` true, nothing makes ``Visited`` false, so from a
start where the walker's cell is visited, ``Visited(X)`` is implied and value iteration
need not track ``Visited`` at all.
"""

from __future__ import annotations

import dataclasses

from ltl2pddl.core.invariants import without_implied
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.symbols import (
    Atom,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    Universe,
)
from ltl2pddl.engines.vi.mdp import value_iteration
from ltl2pddl.ltl import ltl_to_automaton, parse_formula

SIGNATURE = Signature(
    "corridor",
    predicates=(Predicate("At", ("cell",)), Predicate("Visited", ("cell",)),
                Predicate("Adj", ("cell", "cell"))),
    operators=(OperatorSignature("Step", (("X", "cell"), ("Y", "cell"))),),
)
CELLS = ("c1", "c2", "c3", "c4", "c5")
UNIVERSE = Universe(SIGNATURE, tuple(Object(c, "cell") for c in CELLS))
VISITED_X = Literal(LiftedAtom("Visited", ("X",)))
STEP = Effect(add=frozenset({LiftedAtom("At", ("Y",)), LiftedAtom("Visited", ("Y",))}),
              delete=frozenset({LiftedAtom("At", ("X",))}))


def _model(effect: Effect = STEP) -> LearnedModel:
    rule = Rule("Step_1", "Step", (("X", "cell"), ("Y", "cell")), 2,
                (Literal(LiftedAtom("At", ("X",))), Literal(LiftedAtom("Adj", ("X", "Y"))),
                 VISITED_X),
                (Outcome(effect, 0.9),), kept_for_safety=(VISITED_X,))
    return LearnedModel(SIGNATURE, (rule,))


def _start(visited: bool = True) -> frozenset[Atom]:
    adj = {Atom("Adj", (a, b)) for a, b in zip(CELLS, CELLS[1:], strict=False)}
    adj |= {Atom("Adj", (b, a)) for a, b in zip(CELLS, CELLS[1:], strict=False)}
    here = {Atom("At", ("c1",))} | ({Atom("Visited", ("c1",))} if visited else set())
    return frozenset(adj | here)


def test_a_kept_literal_the_models_invariant_implies_is_dropped_and_values_stay() -> None:
    model = _model()
    (rule,) = without_implied(model, _start()).rules
    assert VISITED_X not in rule.precondition and rule.kept_for_safety == ()
    automaton = ltl_to_automaton(parse_formula("F(At(c5) & F At(c2))"))
    whole = value_iteration(model, UNIVERSE, _start(), automaton, reduce=False)
    small = value_iteration(model, UNIVERSE, _start(), automaton)
    assert small.value == whole.value and small.plan == whole.plan
    assert small.expanded < whole.expanded  # Visited is left out of the states


def test_an_invariant_the_start_breaks_keeps_the_literal() -> None:
    """At(c1) without Visited(c1): a step from c1 is not possible in the model, and must
    stay impossible."""
    (rule,) = without_implied(_model(), _start(visited=False)).rules
    assert VISITED_X in rule.precondition
    automaton = ltl_to_automaton(parse_formula("F At(c2)"))
    result = value_iteration(_model(), UNIVERSE, _start(visited=False), automaton)
    assert result.plan is None


def test_an_outcome_that_breaks_the_invariant_keeps_the_literal() -> None:
    forgets = dataclasses.replace(STEP, delete=STEP.delete | {LiftedAtom("Visited", ("X",))})
    (rule,) = without_implied(_model(forgets), _start()).rules
    assert VISITED_X in rule.precondition  # after a step back, At(X) without Visited(X)
    leaves = Effect(add=frozenset({LiftedAtom("At", ("Y",))}),
                    delete=frozenset({LiftedAtom("At", ("X",))}))
    (rule,) = without_implied(_model(leaves), _start()).rules
    assert VISITED_X in rule.precondition  # At(Y) without Visited(Y)


def test_kept_literals_that_only_imply_each_other_stay() -> None:
    """``Visited(X)`` and ``Seen(X)`` always change together, so each implies the other,
    but no condition the data required implies either: dropping both would let the rule
    fire where neither holds."""
    signature = dataclasses.replace(
        SIGNATURE, predicates=SIGNATURE.predicates + (Predicate("Seen", ("cell",)),))
    seen_x = Literal(LiftedAtom("Seen", ("X",)))
    effect = Effect(add=frozenset({LiftedAtom("Visited", ("Y",)), LiftedAtom("Seen", ("Y",))}))
    rule = Rule("Step_1", "Step", (("X", "cell"), ("Y", "cell")), 2,
                (Literal(LiftedAtom("Adj", ("X", "Y"))), VISITED_X, seen_x),
                (Outcome(effect, 1.0),), kept_for_safety=(VISITED_X, seen_x))
    start = _start() | {Atom("Seen", ("c1",))}
    (kept,) = without_implied(LearnedModel(signature, (rule,)), start).rules
    assert kept.precondition == rule.precondition
