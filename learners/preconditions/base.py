"""Precondition learners behind one interface: the logic network and the intersect baseline.

Both map an ExampleSet to a crisp DNF over the feature space's literals (index
``i < F`` for feature ``i`` true, ``i >= F`` for it false).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from learners.features import FeatureSpace
from learners.labels import ExampleSet, dnf_errors, dnf_fires, literal_values

DNF = list[list[int]]


class PreconditionLearner(Protocol):
    def fit(self, examples: ExampleSet, space: FeatureSpace) -> DNF: ...


def _removal_order(conj: Sequence[int], space: FeatureSpace) -> list[int]:
    """Try to drop existential literals first, then negative ones, then positive ones."""
    width = len(space)

    def rank(i: int) -> tuple[int, int, int]:
        # Among equally simple literals the later one goes first, so of two
        # equivalent ones (Connect(X,Y), Connect(Y,X)) the one in parameter order stays.
        lit = space.literals[i % width]
        return (0 if lit.exists else 1 if i >= width else 2, -len(lit.atom.args), -(i % width))

    return sorted(conj, key=rank)


def simplify(examples: ExampleSet, dnf: DNF, space: FeatureSpace) -> DNF:
    """Drop literals and conjunctions that do not change the errors on the data."""
    positives = examples.labels == 1
    literals = np.concatenate([examples.features, 1.0 - examples.features], axis=1)
    dnf = [sorted({_canonical(literals, i) for i in c}) for c in dnf]
    dnf = [c for c in dnf if dnf_fires(examples.features[positives], [c]).any()]
    baseline = dnf_errors(examples, dnf)
    result: DNF = []
    for k, conj in enumerate(dnf):
        current = list(conj)
        for lit in _removal_order(current, space):
            trial = [c for c in current if c != lit]
            candidate = result + [trial] + dnf[k + 1 :]
            if _not_worse(dnf_errors(examples, candidate), baseline):
                current = trial
        result.append(_plain_instead(examples, literals, current, result, dnf[k + 1 :],
                                     baseline, space))
    unique: DNF = []
    for conj in sorted(result, key=len):
        if not any(set(u) <= set(conj) for u in unique):
            unique.append(conj)
    # A conjunction that only re-covers what the others cover is a second name for
    # the same condition (TopEmpty(X) or "nothing on X"); one rule says it.
    for spare in sorted(unique, key=len, reverse=True):
        if len(unique) > 1:
            fewer = [c for c in unique if c is not spare]
            if _not_worse(dnf_errors(examples, fewer), baseline):
                unique = fewer
    return unique


def prune_for_noise(examples: ExampleSet, dnf: DNF, space: FeatureSpace) -> DNF:
    """Drop literals while that makes strictly fewer errors on the data, counted by
    multiplicity: for a DNF that fits the data only up to noise.

    The network trains on class-balanced weights (a rare effect must not lose to the many
    transitions without it), so a single noisy negative, one skill failure among
    thousands of successes, weighs as much as all the positives together. The network
    then keeps a literal that excludes it at the price of ~5% of the positives: in the
    Reacher's layout 4 one failed ``GoToRed()`` (the controller, not a precedence)
    against 83 successes made ``pre BlueVisited()``. Judged by the errors it makes on the
    transitions themselves, ``(always)`` is the better rule (1 error against 98). Only
    strict improvements count, so an exact rule is never touched and a tie keeps the
    literal the network chose.
    """
    current = [list(c) for c in dnf]

    def total(candidate: DNF) -> int:
        return sum(dnf_errors(examples, candidate))

    best = total(current)
    improved = True
    while improved and best > 0:
        improved = False
        for k, conj in enumerate(current):
            for lit in _removal_order(conj, space):
                trial = current[:k] + [[c for c in conj if c != lit]] + current[k + 1:]
                errors = total(trial)
                if errors < best:
                    current, best, improved = trial, errors, True
                    break
            if improved:
                break
    return current


def greedy_conjunction(examples: ExampleSet, space: FeatureSpace,
                       start: Sequence[int] = ()) -> DNF:
    """One conjunction of literals that hold in every positive example, grown a literal
    at a time from ``start`` (an old rule being repaired, ``learners.repair``), each the
    one that excludes most negatives (counted by multiplicity), while some literal
    excludes any.

    A deterministic second opinion for when no restart of the network fits the data: on
    the Reacher's data the network can settle on ``GreenVisited()`` for ``GoToGreen``,
    which misses the first visit to green, where ``RedVisited()`` holds at every success.
    Only literals true at every success are candidates: the world's own precondition held
    wherever the effect happened, and a random skill failure cannot be fitted by giving
    up successes. Ties go to plain literals, then positive ones, then the lower index, so
    the same data always grows the same rule.
    """
    width = len(space)
    literals = literal_values(examples.features)
    positive = examples.labels == 1
    candidates = [i for i in sorted(range(2 * width), key=lambda i: (
        space.literals[i % width].exists, i >= width, i)) if literals[positive, i].all()]
    negative_counts = np.where(positive, 0, examples.counts)
    conj = list(start)
    fires = literals[:, conj].all(axis=1) if conj else np.ones(len(examples), dtype=bool)
    while True:
        left = [(int(negative_counts[fires & ~literals[:, i]].sum()), i)
                for i in candidates if i not in conj]
        excluded, lit = max(left, key=lambda pair: pair[0], default=(0, -1))
        if excluded == 0:
            break
        conj.append(lit)
        fires &= literals[:, lit]
    return [sorted(conj)]


def _plain_instead(examples: ExampleSet, literals: np.ndarray, conj: list[int],
                   before: DNF, after: DNF, baseline: tuple[int, int], space: FeatureSpace
                   ) -> list[int]:
    """``conj`` with each existential literal replaced by a plain one the data cannot tell
    apart from it, where there is one.

    ``hand-empty()`` and ``¬∃Z in-hand(Z)`` are often equally consistent with the data,
    and the network picks either. The plain literal is the better rule: Fast Downward
    turns a negated existential into an axiom whose negation its heuristics compute at a
    cost that grows with the objects, and UP's compilers ground it into a conjunction
    over every object. A replacement must not add errors on the data; among those that
    do not, the one that agrees with the existential on most examples wins, then a
    positive literal, then the one with fewer arguments.
    """
    width = len(space)
    plain = [i for i in range(2 * width) if not space.literals[i % width].exists]
    for lit in [i for i in conj if space.literals[i % width].exists]:
        agreement = (literals[:, plain] == literals[:, [lit]]).sum(axis=0)
        order = sorted(range(len(plain)), key=lambda j: (
            -int(agreement[j]), plain[j] >= width, len(space.literals[plain[j] % width].atom.args),
            plain[j]))
        for j in order:
            candidate = plain[j]
            if candidate in conj:
                continue
            trial = sorted(candidate if i == lit else i for i in conj)
            if _not_worse(dnf_errors(examples, before + [trial] + after), baseline):
                conj = trial
                break
    return conj


def _canonical(literals: np.ndarray, index: int) -> int:
    """The first literal that the data cannot tell from literal ``index``.

    Symmetric relations make pairs like Connect(X,Y) / Connect(Y,X) equal on every
    example; the network may pick either, and this picks the one in parameter
    order, so the same data always reads out as the same rule.
    """
    width = literals.shape[1] // 2
    column = literals[:, index]
    same = np.flatnonzero((literals == column[:, None]).all(axis=0))
    # stay within the same polarity, so a positive literal is never swapped for a negated one
    same = same[(same >= width) == (index >= width)]
    return int(same[0]) if same.size else index


def _not_worse(errors: tuple[int, int], baseline: tuple[int, int]) -> bool:
    return errors[0] <= baseline[0] and errors[1] <= baseline[1]
