"""Conservative completion of a learned precondition.

The logic network keeps only the literals the negatives force on it. When the data
never shows an operator failing for some reason (a truck loading a package while
parked elsewhere: a uniformly random grounding almost never tries exactly that),
the rule comes out too general, and plans on the learned domain fail in the world.

Completion adds back each positive literal that held in *every* positive example,
unless the data shows it to be redundant: if, in every observed state and under
every binding where the learned conjunction holds, the literal holds too (Visited(X)
whenever At(X); Connect(Y,X) whenever Connect(X,Y)), it says nothing new and stays
out. What remains is what the data could not rule out as necessary, which is the
safe side to err on for planning.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence

import numpy as np

from learners.features import FeatureSpace
from learners.labels import ExampleSet
from ltl2pddl.core.rules import Literal, StateIndex, satisfying_bindings

MAX_BINDINGS_PER_STATE = 2000


def complete(
    conjunction: Sequence[int],
    examples: ExampleSet,
    space: FeatureSpace,
    states: Iterable[StateIndex],
) -> list[int]:
    """``conjunction`` (feature indices, as the learners return) plus the literals
    that held in all positives and that the data does not show to be implied."""
    positives = examples.features[examples.labels == 1]
    if positives.shape[0] == 0:
        return list(conjunction)
    always = np.flatnonzero(positives.min(axis=0) > 0.5)
    have = set(conjunction)
    candidates = [
        int(i) for i in always
        if int(i) not in have and not space.literals[int(i)].exists
    ]
    if not candidates:
        return list(conjunction)
    literals = [_literal(space, i) for i in conjunction]
    open_candidates = set(candidates)
    for index in states:
        bindings = satisfying_bindings(literals, space.parameters, index)
        for binding in itertools.islice(bindings, MAX_BINDINGS_PER_STATE):
            for i in list(open_candidates):
                if not space.literals[i].holds(index, binding):
                    open_candidates.discard(i)  # not implied: keep it as a condition
            if not open_candidates:
                break
        if not open_candidates:
            break
    added = [i for i in candidates if i not in open_candidates]  # the rest are implied
    return sorted(have | set(added))


def _literal(space: FeatureSpace, i: int) -> Literal:
    width = len(space)
    lit = space.literals[i % width]
    return lit if i < width else Literal(lit.atom, False, lit.exists)
