"""Eventualities compiled into optional *witness* actions: no sync step, one fluent each.

The sampler's families (ordered visits, OR of sequences, the recursive family,
conjunctions) and most instructions people write use only ``F``, ``&``, ``|`` and
literals. Every such formula is *backward monotone*: true at a position, it is true at
every earlier one. That gives it a normal form with no lookahead. ``F(p & φ1 & φ2)``,
with ``p`` propositional and the ``φi`` backward monotone, holds iff at the *earliest*
position where ``p`` holds (from where the context starts) ``φ1`` and ``φ2`` hold: any
later witness's ``φi`` holds earlier too. So the formula is a positive Boolean
combination of *terms* ``(p, φ1 … φk)``, and each term needs one fact: "``p`` has held
at some position since the term's context began" (``ltl-seen-i``, under the parent
term's fact). That fact is made true by an action, ``ltl-see-i``, that requires ``p`` in
the current state and the parent's fact, and sets the term's. Nothing is forced: a
witness action never has to run, and running it when it may is always sound (it states
what happened), so the planner runs it where it pays. A term's value is its fact and its
``φi``'s; ``&``/``|`` of values get a fluent each, set by 0-cost actions (one for ``&``,
one per operand for ``|``), and the goal is the formula's fluent.

This is the planning-problem counterpart of plan4past's one fluent per sub-formula of a
past formula, for future formulas and without derived predicates or conditional
effects: fluents and actions are linear in the formula, and every engine that reads the
domain reads the product (only positive and negative preconditions on 0-ary fluents).
Unlike the staged encoding (``compile.linear``), there are no per-step obligations to
process, so a plan carries one extra action per witness, not one sync per sub-formula
per step.

The trace convention is the automaton's: the formula reads ``L(s0) … L(sn)``, and a
witness action runs in the state whose label it reads (the start state included).
Where the formula leaves the fragment (``X``, ``U``, ``R``, ``G``, ``W``, ``M``), or
replanning starts from an automaton state, the staged encoding is used.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from unified_planning.model import Problem
from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Not

from ltl2pddl.compile.timeouts import ProductTimeout
from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl import formula as ltl
from ltl2pddl.ltl.progression import DNF, configurations
from ltl2pddl.ltl.terms import (
    expands_within,
    guard_conjunctions,
    in_fragment,
    is_unit,
    terms,
    witness_budget,
)


def _holds(guard: ltl.Formula, truth: Callable[[Atom], bool]) -> bool:
    """A propositional guard's value in the start state."""
    conjunctions = guard_conjunctions(guard)
    assert conjunctions is not None  # checked before
    return any(all(truth(a) == positive for a, positive in c) for c in conjunctions)



@dataclass(frozen=True)
class WitnessEncoding:
    """What the compilation added, for the caller's report."""

    actions: tuple[str, ...]
    fluents: int
    witnesses: int


def compile_witnesses(
    product: Problem,
    normal: ltl.Formula,
    expression: Callable[[Atom], Any],
    fresh: Callable[[str], str],
    initially_true: Callable[[Atom], bool],
    deadline: float | None = None,
    start: DNF | None = None,
) -> WitnessEncoding | None:
    """Add the encoding of ``normal`` (an NNF formula) to ``product``, or return None,
    adding nothing, when the formula is outside the fragment or expands past the bounds.

    ``start``: replanning from a state of the formula's automaton, which has read the
    current state already; its configurations' obligations (eventualities in this
    fragment) are due from the next state on, so their witnesses require ``ltl-moved``,
    which every domain action sets."""
    if not in_fragment(normal):
        return None
    budget = witness_budget(normal)
    options = None if start is None else list(configurations(start))
    if options is None:
        if not expands_within(normal, budget):
            return None
    elif not all(is_unit(o.formula) and o.strong and expands_within(o.formula, budget)
                 for option in options for o in option):
        return None
    builder = _Builder(product, expression, fresh, deadline)
    if options is None:
        root = [t for t in terms(normal)
                if _holds(t.guard, initially_true)]  # position 0: the start's label
        values = [builder.all_of([builder.unit(u, None) for u in t.then]) for t in root]
    else:
        moved = builder.moved()
        values = [builder.all_of([builder.unit(o.formula, moved) for o in option])
                  for option in options]
    product.add_goal(builder.any_of(values))
    return WitnessEncoding(tuple(builder.names), builder.fluents, builder.witnesses)


class _Builder:
    """Adds the fluents and actions, numbering them as it goes."""

    def __init__(self, product: Problem, expression: Callable[[Atom], Any],
                 fresh: Callable[[str], str], deadline: float | None) -> None:
        self.product = product
        self.expression = expression
        self.fresh = fresh
        self.deadline = deadline
        self.names: list[str] = []
        self.fluents = 0
        self.witnesses = 0
        self._true: Any = None

    def _fluent(self, name: str) -> Any:
        fluent = Fluent(self.fresh(name), BoolType())
        self.product.add_fluent(fluent, default_initial_value=False)
        self.fluents += 1
        return fluent()

    def _action(self, name: str) -> InstantaneousAction:
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise ProductTimeout(f"the time was up while compiling the witness encoding, "
                                 f"after {len(self.names)} actions")
        act = InstantaneousAction(self.fresh(name))
        self.product.add_action(act)
        self.names.append(act.name)
        return act

    def moved(self) -> Any:
        """A fluent every domain action sets: a domain action has run."""
        domain = list(self.product.actions)
        moved = self._fluent("ltl-moved")
        for action in domain:
            action.add_effect(moved, True)
        return moved

    def true(self) -> Any:
        """A fluent true from the start (a formula already satisfied at s0)."""
        if self._true is None:
            self._true = self._fluent("ltl-holds")
            self.product.set_initial_value(self._true, True)
        return self._true

    def unit(self, f: ltl.Formula, parent: Any | None) -> Any:
        """The value of a unit (``F``, or ``&``/``|`` of units) in the context ``parent``."""
        if isinstance(f, ltl.Eventually):
            return self.eventually(f, parent)
        assert isinstance(f, ltl.And | ltl.Or), f
        values = [self.unit(g, parent) for g in f.operands]
        return self.all_of(values) if isinstance(f, ltl.And) else self.any_of(values)

    def eventually(self, f: ltl.Eventually, parent: Any | None) -> Any:
        values = []
        for term in terms(f.operand):
            if term.guard == ltl.TRUE:  # holds from where the context starts
                seen = parent if parent is not None else self.true()
                units = [self.unit(u, parent) for u in term.then]
                values.append(self.all_of(units) if units else seen)
                continue
            k = self.witnesses
            self.witnesses += 1
            seen = self._fluent(f"ltl-seen-{k}")
            for j, literals in enumerate(guard_conjunctions(term.guard) or ()):
                act = self._action(f"ltl-see-{k}-{j}")
                if parent is not None:
                    act.add_precondition(parent)
                for atom, positive in literals:
                    expr = self.expression(atom)
                    act.add_precondition(expr if positive else Not(expr))
                act.add_precondition(Not(seen))
                act.add_effect(seen, True)
            # every witness under a unit requires ``seen``: a unit's value implies it
            units = [self.unit(u, seen) for u in term.then]
            values.append(self.all_of(units) if units else seen)
        return self.any_of(values)

    def all_of(self, values: list[Any]) -> Any:
        if not values:
            return self.true()
        if len(values) == 1:
            return values[0]
        both = self._fluent("ltl-all")
        act = self._action("ltl-all")
        for v in values:
            act.add_precondition(v)
        act.add_precondition(Not(both))
        act.add_effect(both, True)
        return both

    def any_of(self, values: list[Any]) -> Any:
        if len(values) == 1:
            return values[0]
        either = self._fluent("ltl-any")
        if not values:
            return either  # nothing sets it: the formula cannot hold
        for v in values:
            act = self._action("ltl-any")
            act.add_precondition(v)
            act.add_precondition(Not(either))
            act.add_effect(either, True)
        return either


__all__ = ["WitnessEncoding", "compile_witnesses"]
