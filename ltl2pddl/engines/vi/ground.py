"""A ground planning task as bit masks: what both grounders produce and the search reads.

A state is an int whose bit ``i`` is ground fluent ``i``. Conjunctions of literals, nearly
all of a STRIPS-like precondition, are two masks; closures remain only for what masks
cannot say (disjunctions, conditional effects).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

from unified_planning.model import FNode, InstantaneousAction
from unified_planning.plans import ActionInstance

Condition = Callable[[int], bool]
"""A ground condition over a state encoded as an int whose bit ``i`` is ground fluent ``i``."""
Effect = tuple[Condition | bool, int, Condition | bool]
"""A ground effect: when the condition holds, set the bit to the value."""


@dataclass(frozen=True)
class GroundAction:
    """One ground action, compiled: masks for the conjunctive part of the precondition,
    a test for the rest, add and delete masks, and conditional effects."""

    action: InstantaneousAction
    parameters: tuple[FNode, ...]
    positive: int
    negative: int
    test: Condition | None
    add: int
    delete: int
    dynamic: tuple[Effect, ...]
    cost: float

    def applicable(self, state: int) -> bool:
        return (state & self.positive == self.positive and not state & self.negative
                and (self.test is None or self.test(state)))

    def apply(self, state: int) -> int:
        """PDDL semantics: every condition and value is read in the old state, deletes happen
        before adds (so an add wins over a delete of the same fluent)."""
        add, delete = self.add, self.delete
        for condition, bit, value in self.dynamic:
            if holds(condition, state):
                if holds(value, state):
                    add |= bit
                else:
                    delete |= bit
        return (state & ~delete) | add

    def instance(self) -> ActionInstance:
        return ActionInstance(self.action, self.parameters)

    def __str__(self) -> str:
        return str(self.instance())


@dataclass(frozen=True)
class GroundTask:
    initial: int
    goal: Condition | bool
    actions: tuple[GroundAction, ...]
    fluents: int
    read: int | None = None
    """The bits some precondition, effect condition or the goal reads (None: unknown)."""

    def relevant(self) -> GroundTask:
        """The task without the fluents nothing reads: they can neither enable an action
        nor satisfy the goal, so every plan of the task without them is a plan of the task
        with them, at the same cost, and states differing only in them are one state. In
        the product of a learned model these are the monotone atoms (Room's
        ``Visited``), which otherwise multiply the states by up to 2^rooms."""
        if self.read is None:
            return self
        keep = self.read
        actions = []
        for action in self.actions:
            dynamic = tuple(d for d in action.dynamic if d[1] & keep)
            add, delete = action.add & keep, action.delete & keep
            if add or delete or dynamic:
                actions.append(replace(action, add=add, delete=delete, dynamic=dynamic))
        return replace(self, initial=self.initial & keep, actions=tuple(actions))


    def possible(self) -> GroundTask:
        """The task without the actions that can never apply: a fluent of their positive
        precondition is false at the start and no action makes it true, or one of their
        negative precondition is true and no action makes it false (static facts, such
        as ``Lock(X,Y,C)`` for the pairs of rooms without a lock; to a fixpoint, since
        an action removed may have been the only one adding a fluent). Grounding keeps
        them, and filed under a fluent that does become true (``HasKey(red)``) they would
        be tested in every state that has it."""
        actions = self.actions
        while True:
            addable = deletable = 0
            for action in actions:
                changed = 0
                for _, bit, _ in action.dynamic:
                    changed |= bit
                addable |= action.add | changed
                deletable |= action.delete | changed
            never_true = ~self.initial & ~addable
            never_false = self.initial & ~deletable
            kept = tuple(a for a in actions
                         if not a.positive & never_true and not a.negative & never_false)
            if len(kept) == len(actions):
                return replace(self, actions=kept)
            actions = kept


def holds(condition: Condition | bool, state: int) -> bool:
    return condition if isinstance(condition, bool) else condition(state)


def conjunction(positive: int, negative: int, rest: list[Condition]) -> Condition:
    def test(s: int) -> bool:
        return s & positive == positive and not s & negative and all(t(s) for t in rest)

    return test


def effect_masks(effects: Iterable[Effect]) -> tuple[int, int, tuple[Effect, ...]]:
    """Unconditional constant effects as add and delete masks; the rest kept to evaluate."""
    add = delete = 0
    dynamic = []
    for condition, bit, value in effects:
        if condition is False:
            continue
        if condition is True and isinstance(value, bool):
            if value:
                add |= bit
            else:
                delete |= bit
        else:
            dynamic.append((condition, bit, value))
    return add, delete, tuple(dynamic)


def any_of(parts: Iterable[Condition | bool]) -> Condition | bool:
    return _fold(parts, True, any)


def all_of(parts: Iterable[Condition | bool]) -> Condition | bool:
    return _fold(parts, False, all)


def _fold(parts: Iterable[Condition | bool], absorbing: bool,
          combine: Callable[[Iterable[bool]], bool]) -> Condition | bool:
    """A disjunction (absorbing True) or conjunction (absorbing False), with constants
    folded: the absorbing constant decides it, the other drops out."""
    parts = list(parts)
    if any(p is absorbing for p in parts):
        return absorbing
    tests = [p for p in parts if not isinstance(p, bool)]
    if not tests:
        return not absorbing
    return lambda s: combine(t(s) for t in tests)
