"""Relearning one operator from what execution showed, without forgetting what was learned.

A model learned from thin data can allow what the world refuses (a door passed while
locked): the plan fails in the world, and the failed attempt is exactly the negative
example the data lacked. ``Relearner`` keeps the training data and every executed
transition, and on a surprise relearns the rules of that operator only, from all of them,
while the other operators keep their rules.

Warm start. For each effect of the operator, the old rule's learned condition (its
precondition without the literals kept for safety) is tried first: if it still classifies
every example right it stays; if not, it is minimally repaired: literals false at some
success are dropped, then literals that hold at every success are added, each the one
that excludes most of the remaining failures (``greedy_conjunction``'s order). Only when
that does not fit the data exactly is the model's own learner (the logic network) trained
on the operator's examples again. Completion then restores what held at every success, as
``learn_model`` does. The repaired rule changes the old one by the fewest literals, which
is what a user reads as "learned from one failed attempt", and it spares the network's
restarts (``ltl2pddl bench adapt`` times both ways on 10,000 transitions).

The learner's own check: every transition of the operator, old and new, must be explained
by the new rules (its successor has a non-zero probability); ``Revision.unexplained``
counts those that are not, which only contradicting data (a skill failure the world did not
report) leaves.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from learners.api import (
    _cluster_effects,
    _estimate_outcomes,
    _Evidence,
    _fit_precondition,
    _make_rule,
    _samples,
    make_learner,
)
from learners.config import LNNConfig
from learners.effects import EffectCluster, Sample, distinct_samples, state_indexes
from learners.features import FeatureSpace, build_feature_space
from learners.labels import ExampleSet, dnf_errors, literal_values
from learners.preconditions.base import DNF, PreconditionLearner, greedy_conjunction
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.revision import Revision, rule_changes
from ltl2pddl.core.rules import Literal, Rule
from ltl2pddl.core.symbols import Signature, Transition, Universe
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, UnknownName, expect_type

__all__ = ["Relearner", "relearn_operator"]


class Relearner:
    """The training data and the transitions executed since, relearning on request.

    Give it the data the model was learned from (a Dataset, several, or a trace file's
    ``read_traces``); ``follow(..., adapt=Relearner(data))`` then calls ``observe`` for
    every executed operator and ``relearn`` when the world contradicts the model. The
    executed transitions accumulate across runs, so a robot that bumped into a locked door
    in one task knows it in the next.
    """

    def __init__(self, data: Dataset | Sequence[Dataset], *, seed: int | None = None) -> None:
        datasets = [data] if isinstance(data, Dataset) else list(data)
        if not datasets:
            raise InputError("Relearner: no training data; relearning from the executed "
                             "transitions alone would forget what the model was learned from")
        for i, d in enumerate(datasets):
            expect_type(d, Dataset, f"Relearner: data[{i}]")
        # checked and made distinct once: the training data do not change between relearnings
        self._training, self._signature = _samples(datasets, None)
        self._executed: dict[Universe, list[Transition]] = {}
        self.seed = seed
        """The learner's seed; None: the one the model was learned with."""

    def observe(self, transition: Transition, universe: Universe) -> None:
        """Keep one executed transition (failed attempts included) as data."""
        self._executed.setdefault(universe, []).append(transition)

    @property
    def executed(self) -> list[Dataset]:
        """The executed transitions so far, one Dataset per world they were seen in."""
        return [Dataset(u, (tuple(ts),), {"source": "execution"})
                for u, ts in self._executed.items()]

    def relearn(self, model: LearnedModel, operator: str,
                evidence: Sequence[Transition] = ()) -> Revision:
        """``operator``'s rules relearned from the training data and every observed
        transition; ``evidence`` are the surprises that asked for it (reported, not
        weighted: they are among the observed transitions already)."""
        executed = [sample for universe, ts in self._executed.items()
                    for sample in distinct_samples(ts, universe)]
        return _relearn(model, self._training + executed, self._signature, operator,
                        evidence, self.seed)


def relearn_operator(
    model: LearnedModel,
    data: Dataset | Sequence[Dataset],
    operator: str,
    *,
    evidence: Sequence[Transition] = (),
    seed: int | None = None,
) -> Revision:
    """``model`` with the rules of ``operator`` relearned from ``data`` (warm-started from
    the old rules, see the module doc); every other rule is kept as it is."""
    samples, signature = _samples(data, None)
    return _relearn(model, samples, signature, operator, evidence, seed)


def _relearn(model: LearnedModel, samples: list[Sample], signature: Signature, operator: str,
             evidence: Sequence[Transition], seed: int | None) -> Revision:
    """``relearn_operator`` on distinct samples already checked against their worlds."""
    expect_type(model, LearnedModel, "relearn_operator: model")
    names = [op.name for op in model.signature.operators]
    if operator not in names:
        raise UnknownName(f"relearn_operator: {operator!r} is not an operator of the model "
                          f"(its operators: {', '.join(names)})")
    if (signature.predicates, signature.operators) != (model.signature.predicates,
                                                       model.signature.operators):
        raise InputError("relearn_operator: the data's vocabulary differs from the model's")
    started = time.perf_counter()
    settings = _Settings.of(model, seed)
    own = [s for s in samples if s.transition.action.operator == operator]
    clusters = _cluster_effects(own, signature).get(operator, [])
    indexes = state_indexes(samples)
    evidence_of = _Evidence(own, indexes, signature)
    observed = list(indexes.values())
    fallback = make_learner(settings.method, settings.config, settings.seed)
    old = tuple(model.rules_for(operator))
    rules: list[Rule] = []
    warm = True
    count = 0
    for cluster in clusters:
        if cluster.is_empty:
            continue
        space = build_feature_space(signature, cluster.parameters)
        learner = _WarmStart(_learned_core(old, cluster, space), fallback)
        dnf, _ = _fit_precondition(cluster, space, evidence_of, learner, observed,
                                   settings.completes, settings.safe)
        warm &= learner.warm
        for conj in dnf:
            count += 1
            rules.append(_make_rule(f"{operator}_{count}", cluster, conj, space, signature))
    rules = _estimate_outcomes(rules, own, indexes, signature,
                               any(c.noise is not None for c in clusters))
    others = tuple(r for r in model.rules if r.operator != operator)
    revised = LearnedModel(model.signature, others + tuple(rules),
                           {**model.metadata, "adapted": True})
    unexplained = sum(s.count for s in own
                      if not _explained(revised, s.transition, s.universe))
    return Revision(operator, revised, rule_changes(operator, old, tuple(rules)),
                    tuple(evidence), sum(s.count for s in own), unexplained,
                    time.perf_counter() - started, warm)


@dataclass(frozen=True)
class _Settings:
    """How the model was learned, as its metadata records it (``learn_model``'s)."""

    method: str
    config: LNNConfig
    seed: int
    completes: bool
    safe: bool

    @classmethod
    def of(cls, model: LearnedModel, seed: int | None) -> _Settings:
        meta = model.metadata
        method = meta.get("method", "lnn")
        hyper = dict(meta.get("hyper_parameters") or {})
        own_seed = hyper.pop("seed", 0)
        fields = set(LNNConfig.__dataclass_fields__)
        config = LNNConfig(**{k: v for k, v in hyper.items() if k in fields})
        if method not in ("lnn", "intersect"):
            method = "lnn"  # a peer's or a hand-written model: our learner relearns it
        return cls(method, config, int(own_seed if seed is None else seed),
                   bool(meta.get("completion", method == "lnn")),
                   bool(meta.get("safe", method == "lnn")))


class _WarmStart:
    """A precondition learner that tries the old rule's condition, minimally repaired,
    before the model's own learner (see the module doc); ``warm`` says whether it did."""

    def __init__(self, core: list[int] | None, fallback: PreconditionLearner) -> None:
        self.core = core
        self.fallback = fallback
        self.warm = True

    def fit(self, examples: ExampleSet, space: FeatureSpace) -> DNF:
        if self.core is not None and examples.positives > 0:
            repaired = _repair(self.core, examples, space)
            if repaired is not None:
                return [repaired]
        self.warm = False
        return self.fallback.fit(examples, space)


def _repair(core: list[int], examples: ExampleSet, space: FeatureSpace) -> list[int] | None:
    """``core`` with its literals false at some success dropped and literals true at every
    success added, most failures excluded first (``greedy_conjunction`` from ``core``),
    until the examples are classified exactly; None when no such repair fits."""
    positive = examples.labels == 1
    holding = literal_values(examples.features)[positive].all(axis=0)
    (conj,) = greedy_conjunction(examples, space, [i for i in core if holding[i]])
    return conj if dnf_errors(examples, [conj]) == (0, 0) else None


def _learned_core(old: Sequence[Rule], cluster: EffectCluster, space: FeatureSpace
                  ) -> list[int] | None:
    """The old rule of the cluster's effect, its learned literals as indices of ``space``
    (a literal kept for safety is the completion's, which runs again); None when no old
    rule has that effect or a literal does not map onto the space."""
    index = {_shape(lit): i for i, lit in enumerate(space.literals)}
    for rule in old:
        if rule.parameters != cluster.parameters or \
                cluster.effect not in {o.effect for o in rule.outcomes}:
            continue
        core = []
        for lit in rule.precondition:
            if lit in rule.kept_for_safety:
                continue
            i = index.get(_shape(lit))
            if i is None:
                return None
            core.append(i if lit.positive else i + len(space))
        return sorted(core)
    return None


def _shape(lit: Literal) -> tuple[object, ...]:
    """A literal's atom with its existential variable (if any) anonymous: a rule names it
    afresh (``K``), the feature space ``Z``."""
    bound = {v for v, _ in lit.exists}
    args = tuple("?" if a in bound else a for a in lit.atom.args)
    return (lit.atom.predicate, args, tuple(t for _, t in lit.exists))


def _explained(model: LearnedModel, t: Transition, universe: Universe) -> bool:
    """Whether ``t``'s successor has a non-zero probability under ``model`` (no rule
    applying predicts that nothing changes)."""
    return any(s == t.next_state and p > 0
               for s, p in model.distribution(t.state, t.action, universe))
