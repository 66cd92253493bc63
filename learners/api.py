"""One call from transitions to a LearnedModel.

Pipeline: distinct samples -> effect clusters per operator -> a precondition per
cluster (examples from all transitions of the operator) -> crisp lifted rules ->
outcome probabilities re-estimated by replaying the rules on the data.
"""

from __future__ import annotations

import time
import warnings
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, TypeVar

from tqdm.auto import tqdm

from learners.clustering import cluster_effects as _cluster_effects
from learners.completion import Completion, complete
from learners.config import METHODS, LNNConfig
from learners.effects import (
    EffectCluster,
    Sample,
    distinct_samples,
    fresh_name,
    state_indexes,
)
from learners.features import FeatureSpace, build_feature_space
from learners.labels import build_examples, dnf_errors, read_through_noise
from learners.preconditions.base import PreconditionLearner
from learners.preconditions.intersect import IntersectLearner
from learners.preconditions.lnn.learner import LogicNetworkLearner
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Binding, LiftedAtom, Literal, Outcome, Rule, StateIndex
from ltl2pddl.core.symbols import Atom, GroundAction, Signature, State, Transition, Universe
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, UnknownName, expect_int, expect_type
from ltl2pddl.io.atoms import AtomError, check_atom, nearest

_T = TypeVar("_T")


@dataclass(frozen=True)
class ClusterReport:
    """What was learned for one effect cluster, for printing and for tests."""

    operator: str
    effect: str
    support: int
    examples: int
    false_negatives: int
    false_positives: int
    noisy: int = 0
    """Transitions the effect explains only up to flipped atoms (``learners.effect_noise``):
    how much of the data was judged noise."""


def make_learner(
    method: str, config: LNNConfig | None = None, seed: int = 0
) -> PreconditionLearner:
    """The precondition learner called ``method``; ``config`` and ``seed`` are the logic
    network's, and the intersect baseline refuses a config rather than ignore it."""
    seed = _check_arguments("make_learner", method, config, seed)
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
    safe: bool = True,
    progress: bool = True,
    **overrides: Any,
) -> LearnedModel:
    """Learn lifted rules from transitions.

    ``data`` is a Dataset, several Datasets over one signature (say, traces of several
    problems of one PDDL domain), or plain transitions together with their ``universe``.
    ``completion`` adds back to each learned rule the conditions that held whenever
    the effect happened and that the data cannot show to be redundant (see
    ``learners.completion``); without it the logic network's rules are the shortest
    the negatives allow, which can be too general where failures are rare. ``safe``
    (the default) restores negative literals as well as positive ones, so that a
    condition such as ``¬full(V)`` that held at every success stays unless the data show
    it unnecessary; ``safe=False`` restores positive ones only, as before, and can give a
    domain whose plans the world rejects. Each rule lists the literals kept this way,
    not required by any failure, in ``Rule.kept_for_safety``.

    ``config`` holds the logic network's hyper-parameters (``LNNConfig``'s defaults
    when omitted); keyword ``overrides`` change single fields of it, so that
    ``learn_model(data, epochs=300, l2=1e-2)`` needs no config object. ``seed`` seeds
    the network's initialisations and minibatches: an int from 0 to 2**32 - 1, the range
    of the command line's ``--seed`` (torch is seeded with ``seed * 1009 + restart``).
    """
    seed = _check_arguments("learn_model", method, config, seed)
    expect_type(completion, bool, "learn_model: completion")
    expect_type(safe, bool, "learn_model: safe")
    expect_type(progress, bool, "learn_model: progress")
    samples, signature = _samples(data, universe)
    lnn = (config or LNNConfig()).updated(**overrides)
    learner = make_learner(method, lnn, seed)
    hyper = {**asdict(lnn), "seed": seed} if method == "lnn" else {}
    completes = completion and method == "lnn"  # completion only repairs the network's rules
    started = time.perf_counter()
    clusters = _cluster_effects(samples, signature)
    indexes = state_indexes(samples)
    bar = tqdm(_clusters_to_learn(clusters, signature), desc=f"learning ({method})",
               disable=not progress, unit="cluster")
    rules, reports = _learn_rules(bar, _Evidence(samples, indexes, signature), learner,
                                  completes, safe)
    noisy = any(c.noise is not None for group in clusters.values() for c in group)
    rules = _estimate_outcomes(rules, samples, indexes, signature, noisy)
    elapsed = time.perf_counter() - started
    metadata = {
        "method": method,
        "hyper_parameters": hyper,
        "completion": completes,
        "safe": completes and safe,
        "transitions": sum(s.count for s in samples),
        "distinct_transitions": len(samples),
        "learning_seconds": round(elapsed, 3),
        "clusters": [r.__dict__ for r in reports],
    }
    if not rules:
        warnings.warn(f"learn_model learned no rules from {metadata['transitions']} "
                      f"transitions: none of them changed the state, so no operator can be "
                      f"planned with; collect more data, or check that the operators can "
                      f"succeed", UserWarning, stacklevel=2)
    return LearnedModel(signature, tuple(rules), metadata)


MAX_SEED = 2**32 - 1
"""The largest seed: the command line's ``--seed`` and numpy's ``RandomState`` take 0 to
2**32 - 1; torch would fail on a seed past 2**64 with an overflow of its own."""


def _check_arguments(where: str, method: str, config: LNNConfig | None, seed: int) -> int:
    """The seed as a plain int, once ``method``, ``config`` and ``seed`` have the types and
    the range learning needs; before any data is read, so the cheap mistakes come first."""
    expect_type(method, str, f"{where}: method", f"a str, one of: {', '.join(METHODS)}")
    expect_type(config, (LNNConfig, type(None)), f"{where}: config",
                "an LNNConfig or None (for single hyper-parameters, pass them as keywords, "
                "e.g. epochs=300)")
    return expect_int(seed, f"{where}: seed", minimum=0, maximum=MAX_SEED)


@dataclass(frozen=True)
class _Evidence:
    """The distinct samples with their shared state indexes, which every step reads."""

    samples: Sequence[Sample]
    indexes: dict[tuple[int, State], StateIndex]
    signature: Signature


def _clusters_to_learn(
    clusters: Mapping[str, Sequence[EffectCluster]], signature: Signature
) -> list[EffectCluster]:
    """The non-empty clusters in the signature's operator order, so rule names are stable."""
    return [c for op in signature.operators for c in clusters.get(op.name, []) if not c.is_empty]


def _learn_rules(
    bar: tqdm[EffectCluster],
    evidence: _Evidence,
    learner: PreconditionLearner,
    completes: bool,
    safe: bool,
) -> tuple[list[Rule], list[ClusterReport]]:
    """Crisp rules, one per conjunction of each cluster's precondition, named
    ``<operator>_<k>`` by their order within the operator."""
    observed = list(evidence.indexes.values())
    rules: list[Rule] = []
    reports: list[ClusterReport] = []
    counters: dict[str, int] = defaultdict(int)
    for cluster in bar:
        bar.set_postfix_str(f"{cluster.operator.name}: {cluster.effect}"[:60])
        space = build_feature_space(evidence.signature, cluster.parameters)
        dnf, report = _fit_precondition(cluster, space, evidence, learner, observed,
                                        completes, safe)
        reports.append(report)
        for conj in dnf:
            counters[cluster.operator.name] += 1
            name = f"{cluster.operator.name}_{counters[cluster.operator.name]}"
            rules.append(_make_rule(name, cluster, conj, space, evidence.signature))
    return rules, reports


def _fit_precondition(
    cluster: EffectCluster,
    space: FeatureSpace,
    evidence: _Evidence,
    learner: PreconditionLearner,
    observed: Sequence[StateIndex],
    completes: bool,
    safe: bool,
) -> tuple[list[Completion], ClusterReport]:
    """The cluster's precondition as a DNF, with its errors on all the operator's data."""
    examples = build_examples(cluster, evidence.samples, space, evidence.indexes)
    learned = learner.fit(examples, space)
    if completes:
        successes = read_through_noise(examples, cluster, space)
        dnf = [complete(conj, successes, space, observed, safe=safe) for conj in learned]
    else:
        dnf = [Completion(tuple(conj), frozenset()) for conj in learned]
    fn, fp = dnf_errors(examples, [list(c.conjunction) for c in dnf])
    report = ClusterReport(cluster.operator.name, str(cluster.effect), len(cluster),
                           len(examples), fn, fp, sum(s.count for s in cluster.noisy))
    return dnf, report


def _samples(
    data: Dataset | Sequence[Dataset] | Sequence[Transition], universe: Universe | None
) -> tuple[list[Sample], Signature]:
    """The distinct samples of ``data`` and the signature they share, after one pass that
    checks every transition against its universe, so that bad input is refused by name
    before any learning rather than giving no rules or a model that planning cannot use."""
    if isinstance(data, Dataset):
        _same_universe(data.universe, universe)
        if len(data) == 0:
            raise InputError("trajectories: the dataset has no transitions to learn from")
        _check_dataset(data, "")
        return distinct_samples(data.transitions, data.universe), data.universe.signature
    if isinstance(data, str | bytes) or not isinstance(data, Iterable):
        raise InputError(f"cannot learn from a {type(data).__name__}; pass a Dataset, "
                         "a list of Datasets, or a list of Transitions with their universe")
    items = list(data)
    if items and isinstance(items[0], Dataset):
        return _samples_of_datasets(items, universe)
    if universe is None:
        raise InputError("plain transitions need the universe (objects) they come from")
    if not isinstance(universe, Universe):
        raise InputError(f"universe: expected a Universe, got a {type(universe).__name__}")
    if not items:
        raise InputError("no transitions to learn from")
    transitions = _all_of(Transition, items, "transitions")
    _Checker(universe).transitions(transitions, "transitions")
    return distinct_samples(transitions, universe), universe.signature


def _samples_of_datasets(
    items: Sequence[object], universe: Universe | None
) -> tuple[list[Sample], Signature]:
    """Several Datasets: one vocabulary (their objects may differ), each checked."""
    datasets = _all_of(Dataset, items, "datasets")
    if universe is not None:
        raise InputError("a universe goes only with plain transitions; each Dataset "
                         "carries its own")
    signature = datasets[0].universe.signature

    def vocabulary(sig: Signature) -> tuple[object, ...]:
        return (sig.predicates, sig.operators, sig.type_parents)

    for i, d in enumerate(datasets[1:], start=1):
        if vocabulary(d.universe.signature) != vocabulary(signature):
            raise InputError(
                f"datasets[{i}]: all datasets must share one signature; "
                f"{d.universe.signature.name!r} differs from {signature.name!r} of "
                f"datasets[0] ({_difference(d.universe.signature, signature)})"
            )
    if not any(len(d) for d in datasets):
        raise InputError(f"no transitions to learn from: all {len(datasets)} datasets are empty")
    out: list[Sample] = []
    for i, d in enumerate(datasets):
        _check_dataset(d, f"datasets[{i}].")
        out.extend(distinct_samples(d.transitions, d.universe))
    return out, signature


def _same_universe(own: Universe, given: Universe | None) -> None:
    """A universe passed beside a Dataset would be ignored: refuse it unless it is the
    Dataset's own, so that the caller does not believe it was used."""
    if given is not None and given != own:
        raise InputError("the universe passed differs from the Dataset's own, which is the "
                         "one its transitions are read in; pass a universe only with plain "
                         "transitions")


def _check_dataset(data: Dataset, prefix: str) -> None:
    """Every step of ``data`` in its own universe, named by trajectory and step; a
    Dataset built in code has not been through ``Dataset.from_json``'s checks."""
    checker = _Checker(data.universe)
    for i, traj in enumerate(data.trajectories):
        for j, t in enumerate(traj):
            where = f"{prefix}trajectories[{i}][{j}]"
            if not isinstance(t, Transition):
                raise InputError(f"{where}: expected a Transition, got {_kind(t)}")
            checker.transition(t, where)


class _Checker:
    """Checks atoms and actions against one universe: names known, arity and argument
    types as declared. Atoms already seen are remembered, since states share most of
    theirs, so a dataset costs one pass over its distinct atoms."""

    def __init__(self, universe: Universe) -> None:
        self.universe = universe
        self.signature = universe.signature
        self.seen: set[Atom] = set()
        # each operator's argument types and its declaration as the messages spell it (atoms
        # are checked by ``check_atom``, the check every atom a user hands us goes through)
        self.operators: dict[str, tuple[tuple[str, ...], str]] = {
            o.name: (tuple(t for _, t in o.parameters),
                     f"{o.name}({', '.join(f'{v}: {t}' for v, t in o.parameters)})")
            for o in universe.signature.operators
        }
        # states checked, by identity: a trajectory passes each state on as the next
        # step's start, and comparing equal states would cost an Atom comparison per atom
        self.seen_states: dict[int, object] = {}

    def transitions(self, items: Sequence[Transition], name: str) -> None:
        for i, t in enumerate(items):
            self.transition(t, f"{name}[{i}]")

    def transition(self, t: Transition, where: str) -> None:
        self.action(t.action, f"{where}.action")
        self.state(t.state, f"{where}.state")
        self.state(t.next_state, f"{where}.next_state")

    def state(self, state: object, where: str) -> None:
        if not isinstance(state, frozenset | set):
            raise InputError(f"{where}: expected a frozenset of Atoms, got {_kind(state)}")
        if id(state) in self.seen_states:
            return
        for atom in state:
            if atom not in self.seen:
                self.atom(atom, where)
                self.seen.add(atom)
        self.seen_states[id(state)] = state  # held, so that its id is not reused

    def atom(self, atom: object, where: str) -> None:
        if not isinstance(atom, Atom):
            raise InputError(f"{where}: expected Atoms, found {_kind(atom)}")
        try:
            check_atom(atom, self.universe)
        except AtomError as exc:
            raise type(exc)(f"{where}: {atom}: {exc}") from None

    def action(self, action: object, where: str) -> None:
        if not isinstance(action, GroundAction):
            raise InputError(f"{where}: expected a GroundAction, got {_kind(action)}")
        self.operator(action.operator, action.args, f"{where}: {action}")

    def operator(self, name: str, args: tuple[str, ...], what: str) -> None:
        """Operator ``name`` applied to ``args``, against its declaration."""
        declarations = self.operators
        if name not in declarations:
            known = list(declarations)
            raise UnknownName(f"{what} uses operator {name!r}, which signature "
                              f"{self.signature.name!r} does not declare"
                              f"{nearest(name, known)}; it declares {', '.join(known)}")
        types, declared = declarations[name]
        if len(args) != len(types):
            raise InputError(f"{what} has {len(args)} argument(s), but the signature "
                             f"declares {declared}")
        for arg, type_name in zip(args, types, strict=True):
            if not self.universe.has(arg):
                known = [o.name for o in self.universe.objects]
                raise UnknownName(f"{what}: unknown object {arg!r}{nearest(str(arg), known)}; "
                                  f"the universe has {len(known)} objects, none of that name")
            obj = self.universe.get(arg)
            if not self.signature.is_subtype(obj.type, type_name):
                raise InputError(f"{what}: {arg} is a {obj.type}, but the signature "
                                 f"declares {declared}")


def _all_of(kind: type[_T], items: Sequence[object], name: str) -> list[_T]:
    """``items`` as a list of ``kind``, or an error naming the first item of another kind."""
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise InputError(f"{name}[{i}]: expected a {kind.__name__}, got "
                             f"{_kind(item)}{_hint(item)}")
    return list(items)  # type: ignore[arg-type]  # every item was checked above


def _kind(item: object) -> str:
    """``item``'s type, with its text when that is short enough to read in one line."""
    text = repr(item)
    return type(item).__name__ + (f" {text}" if len(text) <= 40 else "")


def _hint(item: object) -> str:
    """The likely mistake behind an item of the wrong kind."""
    if isinstance(item, Sequence) and item and isinstance(item[0], Transition):
        return "; for trajectories, pass a Dataset or flatten them into one list"
    if isinstance(item, Transition):
        return "; do not mix Datasets with other data"
    return ""


def _difference(sig: Signature, ref: Signature) -> str:
    """What tells two signatures apart, in a few words."""
    for kind, mine, theirs in (
        ("predicates", sig.predicates, ref.predicates),
        ("operators", sig.operators, ref.operators),
        ("types", sig.type_parents, ref.type_parents),
    ):
        if mine != theirs:
            names = {getattr(x, "name", x) for x in mine}
            other = {getattr(x, "name", x) for x in theirs}
            extra, missing = sorted(map(str, names - other)), sorted(map(str, other - names))
            parts = [f"extra {', '.join(extra)}" if extra else "",
                     f"missing {', '.join(missing)}" if missing else ""]
            return f"{kind} differ: " + ("; ".join(p for p in parts if p) or "in order or types")
    return "names only"


def _make_rule(
    name: str,
    cluster: EffectCluster,
    completion: Completion,
    space: FeatureSpace,
    signature: Signature,
) -> Rule:
    width = len(space)
    taken = {v for v, _ in cluster.parameters}
    literals = []
    kept = []
    for i in completion.conjunction:
        lit = space.literals[i % width]
        if lit.exists:
            (z, z_type), = lit.exists
            new = fresh_name(z_type[0].upper() if z_type != "object" else "Z", taken)
            args = tuple(new if a == z else a for a in lit.atom.args)
            atom = LiftedAtom(lit.atom.predicate, args)
            lit = Literal(atom, True, ((new, z_type),))
        literals.append(Literal(lit.atom, bool(i < width), lit.exists))
        if i in completion.kept:
            kept.append(literals[-1])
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
        kept_for_safety=tuple(lit for lit in literals if lit in kept),
    )


def _estimate_outcomes(
    rules: list[Rule],
    samples: Sequence[Sample],
    indexes: dict[tuple[int, State], StateIndex],
    signature: Signature,
    noisy: bool = False,
) -> list[Rule]:
    """Merge rules with equal conditions into one stochastic rule, then count outcomes.

    Each rule's outcome probability is the share of the transitions it fires on
    (first match, as the model predicts) that its effect explains; the rest is the
    chance that the operator does nothing. Where the data are ``noisy`` (the clustering
    found flipped atoms), a transition no outcome explains exactly counts for the
    outcome nearest to it, if nearer than doing nothing: most transitions show a flip
    somewhere, and counting only exact matches put doors' ``pass`` at p = 0.29 at 5% of
    atoms flipped, though it never fails in the world.
    """
    model = LearnedModel(signature, tuple(_merge_equal_conditions(rules)))
    fired, explained = _count_outcomes(model, samples, indexes, noisy)
    return [_reweighted(rule, fired[rule.name], explained) for rule in model.rules]


def _merge_equal_conditions(rules: Sequence[Rule]) -> list[Rule]:
    """One rule per (operator, parameters, precondition), holding all their outcomes, so
    that effects seen under the same condition become one stochastic rule."""
    merged: dict[tuple[str, tuple[tuple[str, str], ...], frozenset[Literal]], Rule] = {}
    for rule in rules:
        key = (rule.operator, rule.parameters, frozenset(rule.precondition))
        if key in merged:
            host = merged[key]
            # clusters whose deletes differ only in optional atoms have one effect: one
            # outcome, not two that split its probability
            effects = {o.effect for o in host.outcomes}
            fresh = tuple(o for o in rule.outcomes if o.effect not in effects)
            merged[key] = Rule(
                host.name, host.operator, host.parameters, host.arity, host.precondition,
                host.outcomes + fresh, host.support + rule.support,
                # a literal one effect's failures required is required of the merged rule
                tuple(lit for lit in host.kept_for_safety if lit in rule.kept_for_safety),
            )
        else:
            merged[key] = rule
    return list(merged.values())


def _count_outcomes(
    model: LearnedModel,
    samples: Sequence[Sample],
    indexes: dict[tuple[int, State], StateIndex],
    noisy: bool = False,
) -> tuple[dict[str, int], dict[tuple[str, int], int]]:
    """Per rule, the transitions it fires on (first match, as the model predicts), and per
    (rule, outcome index) how many of those the outcome's effect explains (exactly, or,
    where the data are ``noisy``, best: see ``_estimate_outcomes``)."""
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
            exact = False
            for k, outcome in enumerate(rule.outcomes):
                ok = any(outcome.effect.apply(t.state, b) == t.next_state for b in bindings)
                explained[(rule.name, k)] += sample.count * ok
                exact |= ok
            if noisy and not exact:
                nearest = _nearest_outcome(rule, t, bindings)
                if nearest is not None:
                    explained[(rule.name, nearest)] += sample.count
            break
    return fired, explained


def _nearest_outcome(rule: Rule, t: Transition, bindings: Sequence[Binding]) -> int | None:
    """The outcome whose prediction differs from ``t``'s successor in the fewest atoms,
    if no more than the state before (doing nothing) does: ``go(r,r)`` deletes and adds
    ``robot-in(r)``, predicting what doing nothing does, and counts as its outcome, as on
    clean data."""
    best, best_distance = None, len(t.state ^ t.next_state) + 1
    for k, outcome in enumerate(rule.outcomes):
        distance = min(len(outcome.effect.apply(t.state, b) ^ t.next_state) for b in bindings)
        if distance < best_distance:
            best, best_distance = k, distance
    return best


def _reweighted(rule: Rule, total: int, explained: Mapping[tuple[str, int], int]) -> Rule:
    """``rule`` with each outcome's share of the ``total`` firings, scaled down only when
    the shares overlap past 1; a rule that never fired keeps its probabilities."""
    if total == 0:
        return rule
    raw = [explained[(rule.name, k)] / total for k in range(len(rule.outcomes))]
    scale = max(1.0, sum(raw))
    outcomes = tuple(
        Outcome(o.effect, round(p / scale, 6)) for o, p in zip(rule.outcomes, raw, strict=True)
    )
    return Rule(rule.name, rule.operator, rule.parameters, rule.arity,
                rule.precondition, outcomes, rule.support, rule.kept_for_safety)


__all__ = ["METHODS", "ClusterReport", "learn_model", "make_learner"]
