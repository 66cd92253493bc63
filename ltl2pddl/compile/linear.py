"""An instruction compiled into a classical problem in size linear in the formula.

Spot's deterministic automaton can be exponential in the formula; the alternating
automaton (``ltl2pddl.ltl.progression``) is not: its states are the formula's
sub-formulas, and where it has a choice (which disjunct, wait or fulfil an eventuality)
the planner makes it. This follows Torres & Baier (IJCAI 2015), with our word convention
(the automaton reads ``L(s0) .. L(sn)``) and a fixed order of the bookkeeping steps.

Encoding, for the NNF sub-formulas ``ψ0 .. ψm-1`` in an order where every sub-formula
comes after the ones that contain it:

* ``ltl-now-i``: ψi must hold in the current state (an obligation to process now);
* ``ltl-next-s-i-P`` / ``ltl-next-w-i-P``: ψi must hold from the next state on, strongly
  (a next state must exist: ``X``, ``U``, ``F``, ``M``) or weakly (``WX``, ``R``, ``G``,
  ``W``); ``P`` is the parity of the step it is due at, so that obligations of the
  current step and of the next one are apart without conditional effects;
* ``ltl-stage-i`` (one of them true while the sync runs), ``ltl-odd`` (the parity) and
  ``sync-pending``;
* every domain action requires ``¬sync-pending`` and sets it and ``ltl-stage-0``; the sync
  then walks the stages in order. At stage i it first turns ψi's obligations due now into
  ``ltl-now-i`` (``expand``), then processes ``ltl-now-i`` by one of ψi's transition's
  choices (``take``: literals as preconditions on the state just produced, sub-formulas
  as ``now`` obligations, which lie at later stages, and obligations for the next step),
  then moves on (``skip``, once nothing of ψi is left). After the last stage ``end``
  flips the parity and clears ``sync-pending``;
* the initial state has ``ltl-now-0`` (the formula) and ``sync-pending``: the first sync
  reads ``L(s0)``, before any domain action;
* the goal: ``¬sync-pending`` and no strong obligation left; a weak one may stay (LTLf:
  the trace may end with a ``G`` pending; co-safe formulas have no weak ones). "None
  left" is checked by a chain of ``ltl-check-j`` actions, one per sub-formula, that ends
  in a positive goal fluent (``_accepted``: a goal of many negations is exponential in
  Fast Downward's translator).

Sizes: for ``m`` sub-formulas that can be due and ``k`` kinds of next-step obligation,
``2m + 2k + 3`` fluents (one ``now`` and one stage each, two parities per kind, the last
stage, ``ltl-odd``, ``sync-pending``), and per sub-formula a handful of actions with a few
conditions each: linear in the formula. The fixed stage order means
the planner never explores two orders of the same bookkeeping, only the choices.
Replanning from an automaton state (a disjunction of configurations of obligations)
starts with those obligations due at the next step, one ``ltl-start-k`` action per
configuration where there are several.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from unified_planning.model import InstantaneousAction as UPInstantaneousAction
from unified_planning.model import Problem
from unified_planning.shortcuts import And, BoolType, Fluent, InstantaneousAction, Not

from ltl2pddl.compile.timeouts import ProductTimeout
from ltl2pddl.compile.witness import WitnessEncoding, compile_witnesses
from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import InputError
from ltl2pddl.ltl import formula as ltl
from ltl2pddl.ltl.progression import (
    Obligation,
    ProgressionAutomaton,
    choices,
    configurations,
    ordered_subformulas,
)
from ltl2pddl.ltl.terms import in_fragment

Resolver = Callable[[Atom, str], Any]


@dataclass(frozen=True)
class LinearEncoding:
    """What the compilation added, for the caller's report."""

    sync_actions: tuple[str, ...]
    fluents: int
    stages: int
    """Sub-formulas processed at each step (staged), or witnesses (``compile.witness``)."""
    kind: str = "staged"
    """``staged``, ``witness``, or ``witness+staged``: a conjunction whose conjuncts in the
    witness fragment have witnesses, and the others the staged encoding."""
    witnesses: int = 0
    """Witnesses beside the stages, in ``witness+staged``."""


def compile_linear(
    product: Problem,
    automaton: ProgressionAutomaton,
    expression: Callable[[Atom], Any],
    fresh: Callable[[str], str],
    initially_true: Callable[[Atom], bool],
    start: int | None = None,
    deadline: float | None = None,
) -> tuple[LinearEncoding, int]:
    """Add the encoding to ``product`` (module docstring); returns what was added and the
    automaton state after ``L(init)`` (the start, when given). A formula of ``F``, ``&``,
    ``|`` and literals, from the automaton's start, gets the witness encoding
    (``compile.witness``) instead: no step-by-step processing at all."""
    fresh_start = start is None or start == automaton.initial
    witness = compile_witnesses(
        product, automaton.normal, expression, fresh, initially_true, deadline,
        start=None if start is None or fresh_start else automaton.dnf_states[start])
    if witness is not None:
        encoding = LinearEncoding(witness.actions, witness.fluents, witness.witnesses,
                                  "witness")
        if not fresh_start:
            assert start is not None
            return encoding, start
        label = frozenset(a for a in automaton.atoms if initially_true(a))
        return encoding, automaton.step(automaton.initial, label)
    domain_actions = list(product.actions)
    for action in domain_actions:
        if not isinstance(action, UPInstantaneousAction):
            raise InputError(f"action {action.name!r} is a {type(action).__name__}; the "
                             f"product takes instantaneous actions only (classical planning)")
    root = automaton.normal
    witnessed: WitnessEncoding | None = None
    if fresh_start and isinstance(root, ltl.And):
        # conjuncts in the witness fragment get witnesses, the rest the staged encoding:
        # the two read the same states and add their own goals, so the product accepts
        # exactly the traces both accept; the sync then processes fewer sub-formulas
        easy = [c for c in root.operands if in_fragment(c)]
        hard = [c for c in root.operands if not in_fragment(c)]
        if easy and hard:
            witnessed = compile_witnesses(
                product, ltl.conj(*easy), expression,
                fresh, initially_true, deadline)
            if witnessed is not None:
                root = ltl.conj(*hard)
    transitions = {f: choices(f) for f in ordered_subformulas(root)}
    # which sub-formulas can be due now, and which obligations for later can be made
    later_kinds: set[tuple[ltl.Formula, bool]] = {
        kind for cs in transitions.values() for c in cs for kind in c.later}
    due: set[ltl.Formula] = {root} | {f for f, _ in later_kinds}
    due |= {g for cs in transitions.values() for c in cs for g in c.now}
    staged = [f for f in transitions if f in due]
    index = {f: i for i, f in enumerate(staged)}

    added: list[Any] = []

    def new_fluent(name: str) -> Any:
        fluent = Fluent(fresh(name), BoolType())
        product.add_fluent(fluent, default_initial_value=False)
        added.append(fluent)
        return fluent

    pending = new_fluent("sync-pending")
    odd = new_fluent("ltl-odd")
    stage = [new_fluent(f"ltl-stage-{i}") for i in range(len(staged) + 1)]
    now = {f: new_fluent(f"ltl-now-{index[f]}") for f in staged}
    later = {(f, strong, parity): new_fluent(
        f"ltl-next-{'s' if strong else 'w'}-{index[f]}-{parity}")
        for f, strong in sorted(later_kinds, key=lambda k: (index[k[0]], k[1]))
        for parity in (0, 1)}
    kinds_of = {f: [s for g, s in later_kinds if g == f] for f in staged}

    for action in domain_actions:
        action.add_precondition(Not(pending()))
        action.add_effect(pending(), True)
        action.add_effect(stage[0](), True)

    names: list[str] = []

    def add(action: InstantaneousAction) -> None:
        product.add_action(action)
        names.append(action.name)

    def parity_condition(act: InstantaneousAction, parity: int) -> None:
        act.add_precondition(odd() if parity else Not(odd()))

    for i, f in enumerate(staged):
        if deadline is not None and time.monotonic() > deadline:
            raise ProductTimeout(f"the time was up while compiling the linear encoding, at "
                                 f"sub-formula {i} of {len(staged)}")
        kinds = kinds_of[f]
        parities = (0, 1) if kinds or any(c.later for c in transitions[f]) else (None,)
        for parity in parities:
            tag = "" if parity is None else f"-{parity}"
            for strong in kinds:
                assert parity is not None
                act = InstantaneousAction(fresh(f"ltl-expand-{'s' if strong else 'w'}-{i}{tag}"))
                act.add_precondition(stage[i]())
                parity_condition(act, parity)
                act.add_precondition(later[(f, strong, parity)]())
                act.add_effect(later[(f, strong, parity)](), False)
                act.add_effect(now[f](), True)
                add(act)
            for k, choice in enumerate(transitions[f]):
                act = InstantaneousAction(fresh(f"ltl-take-{i}-{k}{tag}"))
                act.add_precondition(stage[i]())
                act.add_precondition(now[f]())
                if parity is not None:
                    parity_condition(act, parity)
                    for strong in kinds:  # obligations due now come in first
                        act.add_precondition(Not(later[(f, strong, parity)]()))
                for atom, positive in choice.literals:
                    expr = expression(atom)
                    act.add_precondition(expr if positive else Not(expr))
                act.add_effect(now[f](), False)
                for g in choice.now:
                    act.add_effect(now[g](), True)
                for g, strong in choice.later:
                    assert parity is not None
                    act.add_effect(later[(g, strong, 1 - parity)](), True)
                add(act)
            act = InstantaneousAction(fresh(f"ltl-skip-{i}{tag}"))
            act.add_precondition(stage[i]())
            act.add_precondition(Not(now[f]()))
            if parity is not None:
                parity_condition(act, parity)
                for strong in kinds:
                    act.add_precondition(Not(later[(f, strong, parity)]()))
            act.add_effect(stage[i](), False)
            act.add_effect(stage[i + 1](), True)
            add(act)
    for parity in (0, 1):
        act = InstantaneousAction(fresh(f"ltl-end-{parity}"))
        act.add_precondition(stage[-1]())
        parity_condition(act, parity)
        act.add_effect(stage[-1](), False)
        act.add_effect(pending(), False)
        act.add_effect(odd(), not parity)
        add(act)

    goal = [Not(pending()), *_accepted(fresh, new_fluent, add, domain_actions, pending,
                                        later)]
    if start is None or start == automaton.initial:
        product.set_initial_value(now[root](), True)
        product.set_initial_value(pending(), True)
        product.set_initial_value(stage[0](), True)
        label = frozenset(a for a in automaton.atoms if initially_true(a))
        reached = automaton.step(automaton.initial, label)
    else:
        reached = start
        options = list(configurations(automaton.dnf_states[start]))
        if not options:  # a dead state: no plan can satisfy the formula any more
            goal.append(new_fluent("ltl-dead")())
        elif len(options) == 1:
            for obligation in options[0]:
                product.set_initial_value(_due(later, obligation)(), True)
        else:
            started = new_fluent("ltl-started")
            for action in domain_actions:
                action.add_precondition(started())
            for k, option in enumerate(options):
                act = InstantaneousAction(fresh(f"ltl-start-{k}"))
                act.add_precondition(Not(started()))
                act.add_effect(started(), True)
                for obligation in option:
                    act.add_effect(_due(later, obligation)(), True)
                add(act)
            goal.append(started())
    product.add_goal(And(*goal))
    if witnessed is not None:
        return LinearEncoding(witnessed.actions + tuple(names), witnessed.fluents + len(added),
                              len(staged), "witness+staged", witnessed.witnesses), reached
    return LinearEncoding(tuple(names), len(added), len(staged)), reached


def _accepted(fresh: Callable[[str], str],
              new_fluent: Callable[[str], Any], add: Callable[[InstantaneousAction], None],
              domain_actions: list[Any], pending: Any,
              later: dict[tuple[ltl.Formula, bool, int], Any]) -> list[Any]:
    """The goal's "no strong obligation left", as a chain of checks ending in one
    positive fluent.

    Written as a goal of negated fluents, it is exponential for Fast Downward: its
    translator groups the obligation fluents into multi-valued variables and multiplies a
    negated value out into each of the others, for every obligation at once (mixed
    formulas of 16 atoms did not finish translating in 120 s). One check per sub-formula,
    ``ltl-accept-j`` (no ``j``-th obligation of either parity, after ``accept-j-1``), keeps
    each operator's negations to two. The first check stops domain actions, so nothing
    checked can come back."""
    strong = list(dict.fromkeys(f for f, s, _ in later if s))  # in stage order
    if not strong:
        return []
    checked = [new_fluent(f"ltl-accept-{j}") for j in range(len(strong))]
    for action in domain_actions:
        action.add_precondition(Not(checked[0]()))
    for j, f in enumerate(strong):
        act = InstantaneousAction(fresh(f"ltl-check-{j}"))
        act.add_precondition(Not(pending()))
        if j:
            act.add_precondition(checked[j - 1]())
        for parity in (0, 1):
            act.add_precondition(Not(later[(f, True, parity)]()))
        act.add_effect(checked[j](), True)
        add(act)
    return [checked[-1]()]


def _due(later: dict[tuple[ltl.Formula, bool, int], Any], obligation: Obligation) -> Any:
    """The fluent of an obligation due at the next step, parity 0 (the initial parity)."""
    found = later.get((obligation.formula, obligation.strong, 0))
    if found is None:
        raise InputError(f"obligation {obligation.formula} is not one the formula's "
                         f"alternating automaton makes")
    return found
