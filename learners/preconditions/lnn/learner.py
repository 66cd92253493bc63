"""The paper's precondition learner: a logic network trained per effect cluster."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from learners.config import LNNConfig
from learners.features import FeatureSpace
from learners.labels import ExampleSet, dnf_errors
from learners.preconditions.base import DNF, greedy_conjunction, prune_for_noise, simplify


@dataclass(frozen=True)
class LogicNetworkLearner:
    """Train the logic network, read it out crisply, and keep the best of a few restarts.

    The crisp readout is then simplified against the same data: a literal is dropped
    when the rule classifies every example as well without it, so that redundant
    literals the network did not bother to switch off do not reach the PDDL. Where no
    restart fits the data exactly (noise: a skill that failed where the rule holds), a
    literal is also dropped when the rule then makes fewer errors on the transitions
    (``prune_for_noise``): the balanced training weights would otherwise let one noisy
    failure outweigh every success. Before that, a conjunction grown greedily
    (``greedy_conjunction``) replaces the network's rule when it makes fewer errors: the
    network's restarts can all miss a rule that fits.
    """

    config: LNNConfig = field(default_factory=LNNConfig)
    seed: int = 0

    def fit(self, examples: ExampleSet, space: FeatureSpace) -> DNF:
        from learners.preconditions.lnn.network import LogicNetwork, crisp_dnf, train_network

        if examples.positives == 0:
            return []
        if not (examples.labels == 0).any():
            return [[]]
        weights = np.sqrt(examples.counts)
        positive = examples.labels == 1
        # Balance the classes: a rare effect (opening a lock) must not lose to the
        # many transitions where nothing of the kind happened.
        weights = np.where(
            positive, weights / weights[positive].sum(), weights / weights[~positive].sum()
        )
        best: tuple[tuple[int, int], DNF] | None = None
        for attempt in range(self.config.restarts):
            def exact(net: LogicNetwork) -> bool:
                return dnf_errors(examples, crisp_dnf(net)) == (0, 0)

            net = train_network(examples.features, examples.labels, weights, self.config,
                                seed=self.seed * 1009 + attempt, done=exact)
            dnf = simplify(examples, crisp_dnf(net), space)
            key = _rank(examples, dnf)
            if best is None or key < best[0]:
                best = (key, dnf)
            if key[0] == 0:
                break
        assert best is not None
        if best[0][0] > 0:
            grown = simplify(examples, greedy_conjunction(examples, space), space)
            key = _rank(examples, grown)
            if key[0] < best[0][0]:
                best = (key, grown)
        if best[0][0] == 0:
            return best[1]
        return prune_for_noise(examples, best[1], space)


def _rank(examples: ExampleSet, dnf: DNF) -> tuple[int, int]:
    """(errors on the data, literals): the lower, the better the rule."""
    fn, fp = dnf_errors(examples, dnf)
    return fn + fp, sum(len(c) for c in dnf)
