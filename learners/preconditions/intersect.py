"""The cluster-and-intersect baseline: the literals that held in every positive example."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learners.features import FeatureSpace
from learners.labels import ExampleSet
from learners.preconditions.base import DNF


@dataclass(frozen=True)
class IntersectLearner:
    """Cluster-and-intersect (LOFT / predicators): every positive literal true in all positives.

    It needs no negatives and never overfits them, but it keeps every coincidence of
    the positives and cannot express "no key here", so its rules overlap. Above all it
    cannot learn a negative precondition: on a domain where passing a door needs
    ``¬locked(k)`` (tests/pddl/doors.pddl) its rule lets the robot through locked doors,
    so every plan is invalid, while its held-out accuracy stays at 100% because random
    walks rarely try a locked door. Judge it by plan validity (``ltl2pddl bench
    learning``), not by accuracy.
    """

    def fit(self, examples: ExampleSet, space: FeatureSpace) -> DNF:
        positives = examples.features[examples.labels == 1]
        if positives.shape[0] == 0:
            return []
        always = positives.min(axis=0) > 0.5
        plain = np.array([not lit.exists for lit in space.literals])
        return [list(np.flatnonzero(always & plain))]
