"""Labelled examples for one effect cluster's precondition.

An example is a transition under one binding of the rule's variables. It is
positive when it is a member of the cluster under its own binding, negative when
applying the cluster's effect under that binding would predict the wrong
successor, and left out when the effect would predict it correctly anyway
(boarding a passenger who already boarded changes nothing, and the rule may say so).
Judging each binding separately also forces the rule to pin down its effect
variables: "some room holds a key" is not enough, it must be *this* key.

The cluster's *noisy* members (its effect seen through flipped atoms, see
``learners.effect_noise``) are positives under the binding nearest to their effect, and
only under it: at 5% of atoms flipped, 214 of lift's 231 observed ``enter``s show a flip
somewhere, and on the 17 clean ones alone the network required "nobody wants floor f",
true in all 17 by chance, and found no plan for the larger problems. Their states are
noisy, as the negatives' are; the network's loss tolerates that, and
``read_through_noise`` allows for it in what the completion reads as having held at
every success.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from learners.effect_noise import nearest_binding, noise_allowance
from learners.effects import EffectCluster, Sample, explains
from learners.features import FeatureSpace
from ltl2pddl.core.rules import StateIndex
from ltl2pddl.core.symbols import State


@dataclass(frozen=True)
class ExampleSet:
    """Unique (features, label) rows with their multiplicities."""

    features: np.ndarray
    labels: np.ndarray
    counts: np.ndarray

    @property
    def positives(self) -> int:
        return int(self.counts[self.labels == 1].sum())

    def __len__(self) -> int:
        return int(self.features.shape[0])


def build_examples(
    cluster: EffectCluster,
    samples: Sequence[Sample],
    space: FeatureSpace,
    indexes: Mapping[tuple[int, State], StateIndex],
) -> ExampleSet:
    arity = cluster.operator.arity
    params = [v for v, _ in cluster.parameters[:arity]]
    extra = cluster.extra
    member_binding = {id(s): b for s, b in cluster.members}
    noisy = {id(s) for s in cluster.noisy}
    rows: dict[tuple[bytes, int], int] = {}
    width = len(space)
    for sample in samples:
        t = sample.transition
        if t.action.operator != cluster.operator.name:
            continue
        index = indexes[(id(sample.universe), t.state)]
        if id(sample) in noisy:
            binding = nearest_binding(cluster, t, sample.universe)
            if binding is not None:
                key = (space.row(index, binding).tobytes(), 1)
                rows[key] = rows.get(key, 0) + sample.count
            continue
        base = dict(zip(params, t.action.args, strict=True))
        own = member_binding.get(id(sample))
        domains = [sample.universe.of_type(tp) for _, tp in extra]
        for combo in itertools.product(*domains):
            binding = dict(base)
            binding.update({v: o for (v, _), o in zip(extra, combo, strict=True)})
            if own is not None and all(own[v] == binding[v] for v, _ in extra):
                label = 1
            elif explains(cluster.effect, t, binding, cluster.optional):
                continue
            else:
                label = 0
            key = (space.row(index, binding).tobytes(), label)
            rows[key] = rows.get(key, 0) + sample.count
    if not rows:
        return ExampleSet(np.zeros((0, width), np.float32), np.zeros(0), np.zeros(0))
    feats = np.stack([np.frombuffer(k[0], dtype=np.float32) for k in rows])
    labels = np.array([k[1] for k in rows], dtype=np.float32)
    counts = np.array(list(rows.values()), dtype=np.float32)
    return ExampleSet(feats, labels, counts)


NOISE_POSITIVE_SHARE = 0.1
"""Where the data show noise, the least share of a cluster's successes that may lack a
literal and still have it read as held at every success (``read_through_noise``)."""


def read_through_noise(
    examples: ExampleSet, cluster: EffectCluster, space: FeatureSpace
) -> ExampleSet:
    """``examples`` with each plain literal that fails in no more positives than noise
    explains read as holding in all of them (and one that holds in no more than that,
    as failing in all): for the completion, which keeps what held at every success.

    A success's state can be wrong about an atom its effect leaves alone: at most at
    ``FlipRates.misread`` per positive, and the positives that noise may so account for
    are ``noise_allowance``'s, at the clustering's significance. A failure can also
    pass for a success, when noise gave its successor the effect (a failed unlock whose
    successor lost ``locked(k)``): ``FlipRates.mimicked`` per failure, so the negatives
    bound how many positives may come from states where the action could not work. At
    5% of atoms flipped, doors' random walks try ``unlock`` mostly where it fails, and a
    quarter of its positives were such failures: ``at(from)`` and ``door(from,to,k)``
    failed in them, were no longer "held at every success", and the learned ``unlock``
    opened doors from anywhere. ``NOISE_POSITIVE_SHARE`` is the floor of all three.
    Without this, one misread success takes a condition out of "held at every success":
    at 5% of atoms flipped, 2 of porter's 175 clean picks missed ``robot-in(r)``, and
    the learned ``pick`` took parcels from any room. On clean data the rates are 0
    (``cluster.noise`` is None) and the examples are returned as they are.
    """
    noise = cluster.noise
    positive = examples.labels == 1
    if noise is None or not positive.any():
        return examples
    params = frozenset(v for v, _ in cluster.parameters[: cluster.operator.arity])
    counts = examples.counts[positive]
    rows = examples.features[positive].copy()
    total = float(counts.sum())
    failures = float(examples.counts[~positive].sum())
    pseudo = noise_allowance(failures * noise.mimicked(cluster.effect, cluster.optional, params))
    floor = max(pseudo, int(NOISE_POSITIVE_SHARE * total))
    for i, lit in enumerate(space.literals):
        if lit.exists:
            continue
        named = tuple(a in params for a in lit.atom.args)
        allowed = max(noise_allowance(total * noise.misread(lit.atom.predicate, named)), floor)
        holds = rows[:, i] > 0.5
        failing, holding = float(counts[~holds].sum()), float(counts[holds].sum())
        if 0 < failing <= allowed and failing < holding:
            rows[:, i] = 1.0
        elif 0 < holding <= allowed and holding < failing:
            rows[:, i] = 0.0
    features = examples.features.copy()
    features[positive] = rows
    return ExampleSet(features, examples.labels, examples.counts)


def dnf_errors(examples: ExampleSet, dnf: Sequence[Sequence[int]]) -> tuple[int, int]:
    """(false negatives, false positives) of a crisp DNF, weighted by multiplicity."""
    fire = dnf_fires(examples.features, dnf)
    fn = int(examples.counts[(examples.labels == 1) & ~fire].sum())
    fp = int(examples.counts[(examples.labels == 0) & fire].sum())
    return fn, fp


def literal_values(features: np.ndarray) -> np.ndarray:
    """Each example's truth value of every literal: column ``i < F`` feature ``i``,
    column ``F + i`` its negation."""
    return np.concatenate([features, 1.0 - features], axis=1) > 0.5


def dnf_fires(features: np.ndarray, dnf: Sequence[Sequence[int]]) -> np.ndarray:
    literals = literal_values(features)
    fire = np.zeros(features.shape[0], dtype=bool)
    for conj in dnf:
        cols = list(conj)
        fire |= literals[:, cols].all(axis=1) if cols else True
    return fire
