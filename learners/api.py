"""One call from transitions to a LearnedModel.

Pipeline: distinct samples -> effect clusters per operator -> a precondition per
cluster (examples from all transitions of the operator) -> crisp lifted rules ->
outcome probabilities re-estimated by replaying the rules on the data.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from tqdm.auto import tqdm

from learners.completion import complete
from learners.config import METHODS, LNNConfig
from learners.effects import (
    EffectCluster,
    Sample,
    distinct_samples,
    fresh_name,
    state_indexes,
)
from learners.effects import cluster_effects as _cluster_effects
from learners.features import FeatureSpace, build_feature_space
from learners.labels import build_examples, dnf_errors
from learners.preconditions.base import PreconditionLearner
from learners.preconditions.intersect import IntersectLearner
from learners.preconditions.lnn.learner import LogicNetworkLearner
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import LiftedAtom, Literal, Outcome, Rule, StateIndex
from ltl2pddl.core.symbols import Signature, State, Transition, Universe
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, UnknownName


@dataclass(frozen=True)
class ClusterReport:
    """What was learned for one effect cluster, for printing and for tests."""

    operator: str
    effect: str
    support: int
    examples: int
    false_negatives: int
    false_positives: int


def make_learner(
    method: str, config: LNNConfig | None = None, seed: int = 0
) -> PreconditionLearner:
    """The precondition learner called ``method``; ``config`` and ``seed`` are the logic
    network's, and the intersect baseline refuses a config rather than ignore it."""
    if method == "lnn":
        return LogicNetworkLearner(config or LNNConfig(), seed)
    if method == "intersect":
        if config is not None and config != LNNConfig():
            raise InputError("the intersect learner takes no hyper-parameters, got "
                             f"{config}; leave them at their defaults or use method='lnn'")
        return IntersectLearner()
    raise UnknownName(f"unknown learning method {method!r}; choose one of {', '.join(METHODS)}")


def learn_model(
    data: Dataset | Sequence[Dataset] | Sequence[Transition],
    universe: Universe | None = None,
    *,
    method: str = "lnn",
    config: LNNConfig | None = None,
    seed: int = 0,
    completion: bool = True,
    progress: bool = True,
    **overrides: Any,
) -> LearnedModel:
    """Learn lifted rules from transitions.

    ``data`` is a Dataset, several Datasets over one signature (say, traces of several
    problems of one PDDL domain), or plain transitions together with their ``universe``.
    ``completion`` adds back to each learned rule the conditions that held whenever
    the effect happened and that the data cannot show to be redundant (see
    ``learners.completion``); without it the logic network's rules are the shortest
    the negatives allow, which can be too general where failures are rare.

    ``config`` holds the logic network's hyper-parameters (``LNNConfig``'s defaults
    when omitted); keyword ``overrides`` change single fields of it, so that
    ``learn_model(data, epochs=300, l2=1e-2)`` needs no config object. ``seed`` seeds
    the network's initialisations and minibatches.
    """
    samples, signature = _samples(data, universe)
    lnn = (config or LNNConfig()).updated(**overrides)
    learner = make_learner(method, lnn, seed)
    hyper = {**asdict(lnn), "seed": seed} if method == "lnn" else {}
    started = time.perf_counter()
    clusters = _cluster_effects(samples, signature)
    indexes = state_indexes(samples)
    observed = list(indexes.values())
    work = [c for op in signature.operators for c in clusters.get(op.name, []) if not c.is_empty]
    rules: list[Rule] = []
    reports: list[ClusterReport] = []
    bar = tqdm(work, desc=f"learning ({method})", disable=not progress, unit="cluster")
    counters: dict[str, int] = defaultdict(int)
    for cluster in bar:
        bar.set_postfix_str(f"{cluster.operator.name}: {cluster.effect}"[:60])
        space = build_feature_space(signature, cluster.parameters)
        examples = build_examples(cluster, samples, space, indexes)
        dnf = learner.fit(examples, space)
        if completion and method == "lnn":
            dnf = [complete(conj, examples, space, observed) for conj in dnf]
        fn, fp = dnf_errors(examples, dnf)
        reports.append(
            ClusterReport(cluster.operator.name, str(cluster.effect), len(cluster), len(examples),
                          fn, fp)
        )
        for conj in dnf:
            counters[cluster.operator.name] += 1
            name = f"{cluster.operator.name}_{counters[cluster.operator.name]}"
            rules.append(_make_rule(name, cluster, conj, space, signature))
    rules = _estimate_outcomes(rules, samples, indexes, signature)
    elapsed = time.perf_counter() - started
    metadata = {
        "method": method,
        "hyper_parameters": hyper,
        "completion": completion and method == "lnn",
        "transitions": sum(s.count for s in samples),
        "distinct_transitions": len(samples),
        "learning_seconds": round(elapsed, 3),
        "clusters": [r.__dict__ for r in reports],
    }
    return LearnedModel(signature, tuple(rules), metadata)


def _samples(
    data: Dataset | Sequence[Dataset] | Sequence[Transition], universe: Universe | None
) -> tuple[list[Sample], Signature]:
    if isinstance(data, Dataset):
        return distinct_samples(data.transitions, data.universe), data.universe.signature
    items = list(data)
    if items and all(isinstance(d, Dataset) for d in items):
        datasets: list[Dataset] = items  # type: ignore[assignment]
        signature = datasets[0].universe.signature
        def vocabulary(sig: Signature) -> tuple[object, ...]:
            return (sig.predicates, sig.operators, sig.type_parents)

        for d in datasets[1:]:
            if vocabulary(d.universe.signature) != vocabulary(signature):
                raise InputError(
                    "all datasets must share one signature; "
                    f"{d.universe.signature.name!r} differs from {signature.name!r}"
                )
        out: list[Sample] = []
        for d in datasets:
            out.extend(distinct_samples(d.transitions, d.universe))
        return out, signature
    if universe is None:
        raise InputError("plain transitions need the universe (objects) they come from")
    if not items:
        raise InputError("no transitions to learn from")
    return distinct_samples(items, universe), universe.signature  # type: ignore[arg-type]


def _make_rule(
    name: str,
    cluster: EffectCluster,
    conj: Sequence[int],
    space: FeatureSpace,
    signature: Signature,
) -> Rule:
    width = len(space)
    taken = {v for v, _ in cluster.parameters}
    literals = []
    for i in conj:
        lit = space.literals[i % width]
        if lit.exists:
            (z, z_type), = lit.exists
            new = fresh_name(z_type[0].upper() if z_type != "object" else "Z", taken)
            args = tuple(new if a == z else a for a in lit.atom.args)
            atom = LiftedAtom(lit.atom.predicate, args)
            lit = Literal(atom, True, ((new, z_type),))
        literals.append(Literal(lit.atom, bool(i < width), lit.exists))
    order = {p.name: k for k, p in enumerate(signature.predicates)}
    literals.sort(key=lambda lit: (not lit.positive, bool(lit.exists), order[lit.atom.predicate],
                                   lit.atom.args))
    return Rule(
        name=name,
        operator=cluster.operator.name,
        parameters=cluster.parameters,
        arity=cluster.operator.arity,
        precondition=tuple(literals),
        outcomes=(Outcome(cluster.effect, 1.0),),
        support=len(cluster),
    )


def _estimate_outcomes(
    rules: list[Rule],
    samples: Sequence[Sample],
    indexes: dict[tuple[int, State], StateIndex],
    signature: Signature,
) -> list[Rule]:
    """Merge rules with equal conditions into one stochastic rule, then count outcomes.

    Each rule's outcome probability is the share of the transitions it fires on
    (first match, as the model predicts) that its effect explains; the rest is the
    chance that the operator does nothing.
    """
    merged: dict[tuple[str, tuple[tuple[str, str], ...], frozenset[Literal]], Rule] = {}
    for rule in rules:
        key = (rule.operator, rule.parameters, frozenset(rule.precondition))
        if key in merged:
            host = merged[key]
            merged[key] = Rule(
                host.name, host.operator, host.parameters, host.arity, host.precondition,
                host.outcomes + rule.outcomes, host.support + rule.support,
            )
        else:
            merged[key] = rule
    model = LearnedModel(signature, tuple(merged.values()))
    fired: dict[str, int] = defaultdict(int)
    explained: dict[tuple[str, int], int] = defaultdict(int)
    for sample in samples:
        t = sample.transition
        index = indexes[(id(sample.universe), t.state)]
        for rule in model.rules_for(t.action.operator):
            bindings = list(rule.bindings(index, t.action))
            if not bindings:
                continue
            fired[rule.name] += sample.count
            for k, outcome in enumerate(rule.outcomes):
                ok = any(outcome.effect.apply(t.state, b) == t.next_state for b in bindings)
                explained[(rule.name, k)] += sample.count * ok
            break
    out = []
    for rule in model.rules:
        total = fired[rule.name]
        if total == 0:
            out.append(rule)
            continue
        raw = [explained[(rule.name, k)] / total for k in range(len(rule.outcomes))]
        scale = max(1.0, sum(raw))
        outcomes = tuple(
            Outcome(o.effect, round(p / scale, 6)) for o, p in zip(rule.outcomes, raw, strict=True)
        )
        out.append(Rule(rule.name, rule.operator, rule.parameters, rule.arity,
                                  rule.precondition, outcomes, rule.support))
    return out


__all__ = ["METHODS", "ClusterReport", "learn_model", "make_learner"]
