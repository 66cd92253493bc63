"""Conservative completion of a learned precondition: the safe side of what the data allow.

The logic network keeps only the literals the negatives force on it. When the data
never shows an operator failing for some reason (a truck loading a package while
parked elsewhere, a full truck loading another: a uniformly random grounding almost
never tries exactly that), the rule comes out too general, and plans on the learned
domain fail in the world, even at 100% held-out accuracy, since a planner seeks out
exactly the states the data never showed.

Completion adds back each literal, of either sign, that held in *every* positive
example (the principle of SAM learning: what the data cannot show unnecessary stays).
Only a success where the literal did not hold drops it. A literal is never dropped
because the observed states *suggest* the rest of the rule implies it: that reading is
only as good as the states the walks reached. On tests/pddl/doors.pddl, seed 4, every
training problem starts the key in the agent's cell, so in every observed state
``key-at(K,C)`` came with ``at(C)``; dropping ``at(C)`` as implied gave ``take`` a key
from across the grid. A literal a true invariant implies costs nothing to keep (it
holds in every reachable state where the rule applies); a literal the walks happened
to show costs plans, which more data relaxes. The literals added are reported apart
from the ones the failures required (``Completion.kept``), so a user sees where.

``safe=False`` is the behaviour before, kept for comparison: it restores only positive
literals, and drops those the observed states show implied by the rest (in every
observed state and under every binding where the learned conjunction holds, the literal
holds too). It can hand out a domain whose plans the world rejects
(tests/pddl/transport.pddl's ``load`` without ``¬full(V)``; doors' ``take`` without
``at(C)``).

A literal is logically implied by the rest, and left out, only where the rule already
says ``¬∃Z p(…, Z, …)``: then each ``¬p(…, a, …)`` over its parameters follows.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from learners.features import FeatureSpace
from learners.labels import ExampleSet
from ltl2pddl.core.rules import Literal, StateIndex, satisfying_bindings

MAX_BINDINGS_PER_STATE = 2000


@dataclass(frozen=True)
class Completion:
    """A completed conjunction (feature indices, as the learners return them) and which
    of its indices completion added rather than the learner."""

    conjunction: tuple[int, ...]
    kept: frozenset[int]


def complete(
    conjunction: Sequence[int],
    examples: ExampleSet,
    space: FeatureSpace,
    states: Iterable[StateIndex] = (),
    *,
    safe: bool = True,
) -> Completion:
    """``conjunction`` plus the literals that held in all positives, of either sign, but
    those it implies; with ``safe=False``, the positive ones the observed ``states`` do
    not show implied."""
    have = set(conjunction)
    positives = examples.features[examples.labels == 1]
    if positives.shape[0] == 0:
        return Completion(tuple(sorted(have)), frozenset())
    width = len(space)
    plain = np.array([not lit.exists for lit in space.literals], dtype=bool)
    always_true = np.flatnonzero((positives.min(axis=0) > 0.5) & plain)
    candidates = [int(i) for i in always_true if int(i) not in have]
    conj = [literal(space, i) for i in sorted(have)]
    if safe:
        always_false = np.flatnonzero((positives.max(axis=0) < 0.5) & plain)
        candidates += [int(i) + width for i in always_false
                       if not _ruled_out(space.literals[int(i)], conj)]
        added = frozenset(i for i in candidates if i not in have)
    else:
        implied = _implied(conj, {i: literal(space, i) for i in candidates}, space, states)
        added = frozenset(i for i in candidates if i not in implied)
    return Completion(tuple(sorted(have | added)), added)


def _ruled_out(candidate: Literal, conjunction: Sequence[Literal]) -> bool:
    """Whether the conjunction holds a ``¬∃Z p(…)`` of which ``¬candidate`` is an instance:
    its fixed arguments are the candidate's, its quantified ones anything."""
    atom = candidate.atom
    for lit in conjunction:
        if lit.positive or not lit.exists or lit.atom.predicate != atom.predicate:
            continue
        quantified = {v for v, _ in lit.exists}
        bound: dict[str, str] = {}
        if all(bound.setdefault(theirs, mine) == mine if theirs in quantified
               else mine == theirs
               for mine, theirs in zip(atom.args, lit.atom.args, strict=True)):
            return True
    return False


def _implied(conjunction: Sequence[Literal], candidates: dict[int, Literal],
             space: FeatureSpace, states: Iterable[StateIndex]) -> set[int]:
    """The candidates that hold under every binding where ``conjunction`` holds, in every
    state. Each candidate is a plain literal, read as (predicate, variables, sign) and
    looked up by its argument tuple: building an Atom per binding and candidate cost most
    of the time on 100,000 transitions."""
    plain = {i: (lit.atom.predicate, lit.atom.args, lit.positive)
             for i, lit in candidates.items()}
    implied = set(candidates)  # until a state shows otherwise
    for index in states:
        by_predicate = index.by_predicate
        # a negated candidate whose predicate has no atom here holds under every binding
        open_here = [(i, *plain[i]) for i in implied
                     if plain[i][2] or plain[i][0] in by_predicate]
        if not open_here:
            continue
        bindings = satisfying_bindings(conjunction, space.parameters, index)
        for binding in itertools.islice(bindings, MAX_BINDINGS_PER_STATE):
            refuted = [entry for entry in open_here
                       if (tuple(binding[v] for v in entry[2])
                           in by_predicate.get(entry[1], ())) != entry[3]]
            for entry in refuted:
                implied.discard(entry[0])  # not implied: keep it as a condition
                open_here.remove(entry)
            if not open_here:
                break
        if not implied:
            break
    return implied



def literal(space: FeatureSpace, i: int) -> Literal:
    """Feature index ``i`` as a literal: indices past the space's width are negations."""
    width = len(space)
    lit = space.literals[i % width]
    return lit if i < width else Literal(lit.atom, False, lit.exists)
