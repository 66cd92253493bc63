"""Effect clusters: transitions of one operator grouped by their lifted effects.

Two transitions share a cluster when their add/delete lists are equal under a
one-to-one mapping of objects that sends each action argument to its parameter.
Objects the effect touches but the action does not name (the key colour) become
effect variables; they are later bound by the precondition.

A transition whose observed change is smaller than a cluster's effect only because
some added atoms were already true (entering an already visited room) is folded
into that cluster: the lifted effect then explains both, and the precondition
learner does not have to tell apart rooms by whether they were visited.

Clusters that add the same atoms (or some of them, the others already true) and differ
in what they delete are merged when the union of their deletes explains every member:
the Reacher's ``GoToGreen()`` deletes ``AtRed()`` coming from red and ``AtBlue()`` coming
from blue, and one rule deleting both (PDDL deletes an atom that is false to no
effect) is the operator, where the clusters would be one rule per ball the arm came
from, each with a precondition naming that ball. The deletes so added are *optional*:
unlike a cluster's own deletes (see ``explains``), they need not hold, so they do not
become preconditions.

Observed states can be noisy (a labelling function that misses or hallucinates atoms;
see ``ltl2pddl.data.noise``): a transition then shows its effect plus the atoms that
flipped, and one effect splits into a large cluster and many small ones, each a rule the
planner could exploit (a block made free out of thin air). ``_fold_noise`` folds a small
cluster into a larger one when the data explain it as that cluster's transitions seen
through flipped atoms: the flips it needs are seen as often elsewhere (in other
clusters, of any operator, where they are one flip away from a larger cluster), so
that the cluster is no bigger than chance would make it. Its transitions become the
host's *noisy* members: left out of the host's examples (neither positives, whose
states would be suspect, nor negatives, which they are not). On clean data no flip is
seen anywhere, so nothing is folded as noise, and a rare effect seen more often than
its flips explain (Room's key pickup) stays a cluster of its own.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

from ltl2pddl.core.rules import Effect, LiftedAtom, StateIndex
from ltl2pddl.core.symbols import Atom, OperatorSignature, Signature, State, Transition, Universe
from ltl2pddl.errors import InputError

MAX_EFFECT_VARIABLES = 4
NOISE_MAX_FLIPS = 16
"""The most flipped atoms a cluster may need to be explained as a larger one's noise."""
NOISE_SIGNIFICANCE = 1e-3
"""A cluster bigger than its flips explain with this probability is an effect of its own."""
NOISE_RATE_SLACK = 2.0
"""How far above its estimate a cluster's expected count under noise may be: a flip's
rate pools the atoms of its shape, true in some states and false in others, which noise
flips at different rates, so the estimate can be off by about the share of either."""
NOISE_RATE_HOSTS = 8
"""The largest clusters of each operator against which flip rates are measured."""
NOISE_SAMPLE = 25
"""How many members of a cluster are asked for its flips against a host."""
NOISE_FAMILY_SAMPLE = 400
"""How many of a cluster's noisy transitions are asked for their flips, to measure rates."""


@dataclass(frozen=True)
class Sample:
    """A distinct transition, the world it happened in, and how often it was seen."""

    transition: Transition
    universe: Universe
    count: int = 1


def distinct_samples(
    transitions: Iterable[Transition], universe: Universe
) -> list[Sample]:
    """Collapse repeated transitions (costs aside): learning only needs each once."""
    counts: dict[Transition, int] = defaultdict(int)
    for t in transitions:
        counts[Transition(t.state, t.action, t.next_state)] += 1
    return [Sample(t, universe, n) for t, n in counts.items()]


@dataclass(frozen=True)
class EffectCluster:
    """A lifted effect with the transitions it explains and their bindings."""

    operator: OperatorSignature
    effect: Effect
    extra: tuple[tuple[str, str], ...]
    members: tuple[tuple[Sample, Mapping[str, str]], ...]
    optional: frozenset[LiftedAtom] = frozenset()
    """Deletes that need not hold (merged in from clusters that deleted other atoms)."""
    noisy: tuple[Sample, ...] = ()
    """Transitions the effect explains only up to flipped atoms (``_fold_noise``): left
    out of the cluster's examples, since their states cannot be trusted either."""
    noise: FlipRates | None = field(default=None, compare=False)
    """The flip rates the data show, where they show noise (None on clean data): what
    the precondition's completion may allow for (``FlipRates.hidden``)."""

    @property
    def parameters(self) -> tuple[tuple[str, str], ...]:
        return self.operator.parameters + self.extra

    @property
    def is_empty(self) -> bool:
        return self.effect.is_empty()

    @cached_property
    def support(self) -> int:
        """How many transitions the cluster's members stand for (computed once: folding
        asks it of every pair of clusters)."""
        return sum(s.count for s, _ in self.members)

    def __len__(self) -> int:
        return self.support


def fresh_name(base: str, taken: Iterable[str]) -> str:
    used = set(taken)
    if base not in used:
        return base
    for i in itertools.count(1):
        candidate = f"{base}{i}"
        if candidate not in used:
            return candidate
    raise AssertionError("unreachable")


def _type_letter(type_name: str) -> str:
    letter = next((ch for ch in type_name if ch.isalpha()), "v").upper()
    return "Z" if type_name == "object" else letter


def lift_transition(
    t: Transition, operator: OperatorSignature, universe: Universe
) -> tuple[Effect, tuple[tuple[str, str], ...], dict[str, str]]:
    """The canonical lifted effect of ``t``, its effect variables and the full binding.

    Canonical means: among all orders of the extra objects, the one whose lifted
    effect sorts first, so equal effects up to renaming get equal keys.
    """
    params = [v for v, _ in operator.parameters]
    names: dict[str, str] = {}
    for var, obj in zip(params, t.action.args, strict=True):
        names.setdefault(obj, var)
    changed = t.added | t.deleted
    extra_objs = sorted({o for a in changed for o in a.args if o not in names})
    if len(extra_objs) > MAX_EFFECT_VARIABLES:
        raise InputError(
            f"{t.action} changes {len(extra_objs)} objects it does not name "
            f"(more than {MAX_EFFECT_VARIABLES}); such effects cannot be lifted"
        )
    best: tuple[tuple[str, ...], Effect, tuple[tuple[str, str], ...], dict[str, str]] | None = None
    for order in itertools.permutations(extra_objs):
        mapping = dict(names)
        taken = set(params)
        extra: list[tuple[str, str]] = []
        for obj in order:
            type_name = universe.get(obj).type
            var = fresh_name(_type_letter(type_name), taken)
            taken.add(var)
            mapping[obj] = var
            extra.append((var, type_name))
        effect = Effect(_lift(t.added, mapping), _lift(t.deleted, mapping))
        key = _effect_key(effect, extra)
        if best is None or key < best[0]:
            binding = dict(zip(params, t.action.args, strict=True))
            binding.update({mapping[o]: o for o in order})
            best = (key, effect, tuple(extra), binding)
    assert best is not None
    return best[1], best[2], best[3]


def _lift(atoms: Iterable[Atom], mapping: Mapping[str, str]) -> frozenset[LiftedAtom]:
    return frozenset(LiftedAtom(a.predicate, tuple(mapping[o] for o in a.args)) for a in atoms)


def _effect_key(effect: Effect, extra: Sequence[tuple[str, str]]) -> tuple[str, ...]:
    return (
        tuple(sorted(str(a) for a in effect.add)),
        tuple(sorted(str(a) for a in effect.delete)),
        tuple(t for _, t in extra),
    )  # type: ignore[return-value]


def explains(effect: Effect, t: Transition, binding: Mapping[str, str],
             optional: frozenset[LiftedAtom] = frozenset()) -> bool:
    """Whether ``effect`` under ``binding`` turns s into s', deleting only atoms that hold
    (the ``optional`` deletes excepted).

    Requiring the deleted atoms to hold is the STRIPS reading of a delete list.
    Without it an elevator's ``up(f1,f2)`` issued while the lift is already at f2
    would look like a success (add lift-at(f2): already true; delete lift-at(f1):
    already false), and the learner would never learn that the lift must be at f1.
    """
    if any(a.ground(binding) not in t.state for a in effect.delete - optional):
        return False
    return effect.apply(t.state, binding) == t.next_state


def explaining_bindings(
    effect: Effect,
    parameters: Sequence[tuple[str, str]],
    arity: int,
    t: Transition,
    universe: Universe,
    optional: frozenset[LiftedAtom] = frozenset(),
) -> list[dict[str, str]]:
    """Bindings of the effect variables under which ``effect`` turns s into s'.

    One-to-one, as clusters are formed (``lift_transition`` gives each object the action
    does not name a variable of its own): otherwise an effect with a spurious atom
    ``¬free(Z1)`` beside ``¬free(b)`` would explain every clean transition by binding
    Z1 to b, and noisy effects would swallow the clean ones.
    """
    base = dict(zip((v for v, _ in parameters[:arity]), t.action.args, strict=True))
    extra = parameters[arity:]
    named = set(t.action.args)
    found = []
    for combo in itertools.product(*(universe.of_type(tp) for _, tp in extra)):
        if len(set(combo)) < len(combo) or named.intersection(combo):
            continue
        binding = dict(base)
        binding.update({v: o for (v, _), o in zip(extra, combo, strict=True)})
        if explains(effect, t, binding, optional):
            found.append(binding)
    return found


def cluster_effects(
    samples: Sequence[Sample], signature: Signature
) -> dict[str, list[EffectCluster]]:
    """Partition samples by operator, then by lifted effect, then fold subsumed ones and
    the ones explained as noise.

    A transition changing more objects than an effect can lift is refused, unless it is
    explained as noise (``_fold_noise``): flipped atoms touch objects the action never
    did, and one such transition should not stop learning from thousands of others.
    """
    by_op: dict[str, list[Sample]] = defaultdict(list)
    for sample in samples:
        by_op[sample.transition.action.operator].append(sample)
    folded: dict[str, list[EffectCluster]] = {}
    unliftable: dict[str, list[tuple[Sample, InputError]]] = defaultdict(list)
    for op in signature.operators:
        groups: dict[tuple[str, ...], list[tuple[Sample, dict[str, str]]]] = defaultdict(list)
        shapes: dict[tuple[str, ...], tuple[Effect, tuple[tuple[str, str], ...]]] = {}
        for sample in by_op.get(op.name, []):
            try:
                effect, extra, binding = lift_transition(sample.transition, op, sample.universe)
            except InputError as exc:
                unliftable[op.name].append((sample, exc))
                continue
            key = _effect_key(effect, extra)
            groups[key].append((sample, binding))
            shapes[key] = (effect, extra)
        folded[op.name] = [
            EffectCluster(op, shapes[k][0], shapes[k][1], tuple(groups[k])) for k in groups
        ]
    # noise first: a small noisy cluster whose spurious adds are atoms that always hold
    # (room(from)) would otherwise subsume the clean one
    denoised, rates = _fold_noise(folded, unliftable)
    noise = rates if rates.noisy else None
    return {op: [replace(c, noise=noise) for c in _fold_subsumed(_merge_deletes(
        _fold_subsumed(clusters)))] for op, clusters in denoised.items()}


def _size(c: EffectCluster) -> int:
    return len(c.effect.add) + len(c.effect.delete)


def _fold_subsumed(clusters: list[EffectCluster]) -> list[EffectCluster]:
    """Fold each cluster into the smallest larger effect that explains all its members."""
    clusters = sorted(clusters, key=lambda c: (-_size(c), -len(c)))
    kept: list[EffectCluster] = []
    for cluster in clusters:
        if cluster.is_empty:
            kept.append(cluster)
            continue
        target_index = None
        target_bindings: list[dict[str, str]] = []
        candidates = sorted(
            range(len(kept)), key=lambda i: (_size(kept[i]), -len(kept[i]))
        )
        for i in candidates:
            host = kept[i]
            if host.is_empty or _size(host) <= _size(cluster):
                continue
            bindings = []
            for sample, _ in cluster.members:
                found = explaining_bindings(
                    host.effect,
                    host.parameters,
                    host.operator.arity,
                    sample.transition,
                    sample.universe,
                    host.optional,
                )
                if len(found) != 1:
                    break
                bindings.append(found[0])
            else:
                target_index, target_bindings = i, bindings
                break
        if target_index is None:
            kept.append(cluster)
            continue
        host = kept[target_index]
        merged = host.members + tuple(
            (t, b) for (t, _), b in zip(cluster.members, target_bindings, strict=True)
        )
        kept[target_index] = EffectCluster(host.operator, host.effect, host.extra, merged,
                                           host.optional, host.noisy + cluster.noisy)
    return sorted(kept, key=lambda c: (c.is_empty, -len(c)))


def _merge_deletes(clusters: list[EffectCluster]) -> list[EffectCluster]:
    """Merge clusters that add the same atoms into one deleting the union of their deletes,
    where that union explains every member (see the module doc). Only clusters without
    effect variables are merged: their members' bindings are the action's arguments, so
    the merged cluster keeps them as they are. Largest first, each cluster absorbing every
    later one it can."""
    kept: list[EffectCluster] = []
    for cluster in sorted(clusters, key=lambda c: (-len(c), _effect_key(c.effect, c.extra))):
        for i, host in enumerate(kept):
            merged = _union(host, cluster)
            if merged is not None:
                kept[i] = merged
                break
        else:
            kept.append(cluster)
    return kept


def _union(host: EffectCluster, other: EffectCluster) -> EffectCluster | None:
    """``host`` and ``other`` as one cluster, or None if they have effect variables, if
    neither's adds contain the other's (the smaller adds must be the larger ones, some
    already true, as in ``_fold_subsumed``), or if the union mispredicts a member."""
    small, large = sorted((host.effect.add, other.effect.add), key=len)
    if (host.extra or other.extra or host.is_empty or other.is_empty
            or not small <= large or host.effect.delete == other.effect.delete):
        return None
    delete = host.effect.delete | other.effect.delete
    required = (host.effect.delete - host.optional) & (other.effect.delete - other.optional)
    effect = Effect(large, delete)
    optional = delete - required
    members = host.members + other.members
    if not all(explains(effect, s.transition, b, optional) for s, b in members):
        return None
    return EffectCluster(host.operator, effect, (), members, optional,
                         host.noisy + other.noisy)


Flip = tuple[str, str, str, tuple[bool, ...]]
"""The shape of one atom a transition shows against an effect's prediction, as noise
would flip it: ``"+"`` (there, not predicted) or ``"-"`` (predicted, or required as a
delete, but not there); whether the effect adds it (``"add"``), deletes it (``"del"``)
or leaves it alone (``""``), since noise flips atoms that hold and atoms that do not at
different rates, and an added atom holds after, a deleted one before; and, for an atom
left alone, its predicate and which of its arguments the action names (whether its
atoms usually hold depends on them). Flips are counted across operators by shape, since
noise does not depend on the action."""


def _shape(sign: str, kind: str, atom: Atom, named: set[str]) -> Flip:
    if kind:
        # an atom the effect adds (it holds after) or deletes (it held before) flips as
        # any atom that holds does, whatever its predicate: pooled, so that an
        # operator's own add is not the only evidence of how often adds go missing
        return sign, kind, "", ()
    return sign, kind, atom.predicate, tuple(o in named for o in atom.args)


def flips(
    effect: Effect, optional: frozenset[LiftedAtom], t: Transition, binding: Mapping[str, str]
) -> list[Flip]:
    """The atoms by which ``t`` differs from what ``effect`` predicts under ``binding``:
    the successor's atoms the effect does not predict, the ones it predicts but that are
    missing, and the deletes (``optional`` ones aside) that did not hold before."""
    adds = {a.ground(binding) for a in effect.add}
    deletes = {a.ground(binding) for a in effect.delete} - adds
    predicted = (t.state - deletes) | adds
    named = set(t.action.args)

    def kind(atom: Atom) -> str:
        return "add" if atom in adds else "del" if atom in deletes else ""

    found = [_shape("+", kind(a), a, named) for a in t.next_state - predicted]
    found += [_shape("-", kind(a), a, named) for a in predicted - t.next_state]
    for lifted in effect.delete - optional:
        atom = lifted.ground(binding)
        if atom not in t.state and atom not in adds:
            found.append(_shape("-", "del", atom, named))
    return sorted(found)


def nearest_flips(cluster: EffectCluster, t: Transition, universe: Universe) -> list[Flip]:
    """The fewest flips by which ``t`` differs from ``cluster``'s effect, over its one-to-one
    bindings; its effect variables are tried first on the objects ``t`` changed, where
    the effect's own atoms would be."""
    params = [v for v, _ in cluster.parameters[: cluster.operator.arity]]
    base = dict(zip(params, t.action.args, strict=True))
    named = set(t.action.args)
    touched = {o for a in t.added | t.deleted for o in a.args}
    domains = []
    for _, type_name in cluster.extra:
        objects = [o for o in universe.of_type(type_name) if o not in named]
        domains.append([o for o in objects if o in touched] or objects)
    best: list[Flip] | None = None
    for combo in itertools.product(*domains):
        if len(set(combo)) < len(combo):
            continue
        binding = {**base, **{v: o for (v, _), o in zip(cluster.extra, combo, strict=True)}}
        found = flips(cluster.effect, cluster.optional, t, binding)
        if best is None or len(found) < len(best):
            best = found
            if not best:
                break
    # no one-to-one binding (too few objects): nothing the effect says can be checked
    return best if best is not None else [("-", "", "", ())] * (NOISE_MAX_FLIPS + 1)


def _typical_flips(cluster: EffectCluster, host: EffectCluster) -> list[Flip]:
    """The flips by which ``cluster``'s members most often differ from ``host``'s effect
    (``_asked`` members): members share a lifted effect, but the atoms already true before
    may differ. Members the host explains exactly count only if all do (then none is
    flipped: the host subsumes the cluster, which is ``_fold_subsumed``'s business)."""
    seen: Counter[tuple[Flip, ...]] = Counter(
        tuple(nearest_flips(host, s.transition, s.universe))
        for s, _ in _asked(cluster)
    )
    flipped = [f for f in seen if f] or list(seen)
    return list(max(flipped, key=lambda f: (seen[f], len(f))))


def _asked(cluster: EffectCluster) -> tuple[tuple[Sample, Mapping[str, str]], ...]:
    """``NOISE_SAMPLE`` members spread over the cluster: members come in the order of the
    data, one world after another, and the first ones would all be from the first."""
    step = max(1, len(cluster.members) // NOISE_SAMPLE)
    return cluster.members[::step][:NOISE_SAMPLE]


class _Chances:
    """How many atoms of each shape noise could flip in a cluster's transitions: each
    ground atom of the world the change leaves alone, either way (a true one can go
    missing before or after, a false one appear); each added one, missing after; each
    deleted one, missing before or still there after. The mean over ``_asked`` members;
    cached."""

    def __init__(self) -> None:
        self._atoms: dict[int, list[Atom]] = {}
        self._means: dict[int, tuple[object, dict[Flip, float]]] = {}

    def __call__(self, cluster: EffectCluster) -> dict[Flip, float]:
        # by members, which a cluster keeps when it gains noisy ones
        cached = self._means.get(id(cluster.members))
        if cached is None:
            total: Counter[Flip] = Counter()
            asked = _asked(cluster)
            for sample, _ in asked:
                total.update(self.of(sample))
            # the members are held with the answer, so that their id is not reused
            cached = self._means[id(cluster.members)] = (
                cluster.members, {f: n / len(asked) for f, n in total.items()})
        return cached[1]

    def of(self, sample: Sample) -> Counter[Flip]:
        """The chances in one transition, its change taken as its effect's."""
        atoms = self._atoms.get(id(sample.universe))
        if atoms is None:
            atoms = self._atoms[id(sample.universe)] = _ground_atoms(sample.universe)
        t = sample.transition
        named = set(t.action.args)
        added, deleted = t.added, t.deleted
        counts: Counter[Flip] = Counter()
        for atom in atoms:
            if atom in added:
                counts[_shape("-", "add", atom, named)] += 1
            elif atom in deleted:
                counts[_shape("-", "del", atom, named)] += 1
                counts[_shape("+", "del", atom, named)] += 1
            else:
                counts[_shape("+", "", atom, named)] += 1
                counts[_shape("-", "", atom, named)] += 1
        return counts


def _ground_atoms(universe: Universe) -> list[Atom]:
    return [Atom(p.name, args) for p in universe.signature.predicates
            for args in itertools.product(*(universe.of_type(t) for t in p.types))]


@dataclass(frozen=True)
class _Single:
    """A cluster one flip away from a larger one of its operator: evidence of the rate
    of that flip."""

    operator: str
    flip: Flip
    support: int
    host_support: int
    host_chances: float


@dataclass(frozen=True)
class FlipRates:
    """Per-atom flip rates by shape: the support of the clusters one flip away from a
    larger cluster (the ones credible as noise, see ``_flip_rates``), over the chances of
    that flip in the operators' largest clusters that are not near a larger one (for an
    atom flipped alone, the transitions with no flip at all are the ones that could have
    shown it). Counted per operator, so that an operator's own data can be left out."""

    seen: Mapping[str, Counter[Flip]]
    chances: Mapping[str, Counter[Flip]]
    counts_own: bool = True
    """Whether a cluster one flip away is in ``seen`` (measured before any fold), so that
    the rate for judging it must leave it out; measured on the transitions a fold took
    for noise, a cluster is in ``seen`` only if already judged noise on other evidence."""

    def rate(self, flip: Flip, own: Sequence[Flip], support: int,
             leave_out: str | None = None) -> float:
        """The rate of ``flip``, leaving out the cluster being judged (``own`` flips,
        ``support``, where ``counts_own``), so that no cluster is the evidence of its own
        noise, or all the data of operator ``leave_out``, then unsmoothed.

        Where the data show noise at all, a flip never seen alone gets half a sighting:
        with thousands of shapes some are never seen alone by chance, and a rate of 0
        would make a noisy transition that flipped one of them an effect of its own. Clean
        data show none, so nothing is smoothed and nothing is noise.
        """
        seen = sum(c[flip] for op, c in self.seen.items() if op != leave_out)
        chances = sum(c[flip] for op, c in self.chances.items() if op != leave_out)
        if self.counts_own and leave_out is None and list(own) == [flip]:
            seen -= support
        if not chances:
            return 0.0
        smoothing = 0.5 if self.noisy and leave_out is None else 0.0
        return (max(seen, 0) + smoothing) / chances

    @cached_property
    def noisy(self) -> bool:
        """Whether any flip is credibly noise."""
        return any(n for c in self.seen.values() for n in c.values())

    def hidden(self, predicate: str, named: tuple[bool, ...]) -> float:
        """The chance that noise flips an atom of ``predicate`` (``named``: which of its
        arguments the action names) that the effect leaves alone in both states of one
        transition, so that no flip shows: its rate in the state before (a ``"+"`` flip,
        missing there but not after) times its rate in the state after (``"-"``)."""
        return (self.rate(("+", "", predicate, named), (), 0)
                * self.rate(("-", "", predicate, named), (), 0))


def _flip_rates(by_op: Mapping[str, Sequence[EffectCluster]], chances: _Chances) -> FlipRates:
    """First estimate, before any fold: measure each cluster's flips against the
    operator's largest clusters larger than it (``NOISE_RATE_HOSTS`` of them: the noise
    around the real effects is what the rates are about), count the clusters one flip
    away, and the chances in those of the largest that are not.

    A cluster one flip away is evidence only while the other operators' data explain it
    as noise (``_single_is_noise``): noise does not depend on the action, so it shows in
    every operator's data alike where atoms of that shape are. The ones not explained are
    dropped until none is left to drop. The Reacher's clean data have clusters one atom
    apart (``RedVisited()`` added or already true; ``AtRed()`` deleted or not, by where the
    arm came from), as big as each other: a rate measured on them would make noise of
    real effects.
    """
    singles: list[_Single] = []
    total: dict[str, Counter[Flip]] = defaultdict(Counter)
    for op, clusters in by_op.items():
        ranked = sorted(clusters, key=len, reverse=True)
        for k, cluster in enumerate(ranked):
            hosts = [h for h in ranked[: min(k, NOISE_RATE_HOSTS)] if len(h) > len(cluster)]
            paths = [(_typical_flips(cluster, h), h) for h in hosts]
            closest, host = min(paths, key=lambda p: len(p[0]), default=(None, None))
            if (closest is not None and host is not None and len(closest) == 1
                    and not cluster.is_empty):
                singles.append(_Single(op, closest[0], len(cluster), len(host),
                                       chances(host).get(closest[0], 0.0)))
            elif k < NOISE_RATE_HOSTS:
                _add_chances(total[op], cluster, len(cluster), chances)
    while True:
        rates = FlipRates(_seen(singles), total)
        credible = [e for e in singles if _single_is_noise(e, rates)]
        if len(credible) == len(singles):
            return rates
        singles = credible


def _family_rates(kept: Mapping[str, Sequence[EffectCluster]], chances: _Chances) -> FlipRates:
    """Second estimate, once a first fold has told noise from effects: every flip of the
    transitions folded into each cluster (``NOISE_FAMILY_SAMPLE`` of them asked), over
    the chances in all the cluster's transitions. Under heavy noise few transitions
    flip one atom alone, and most of the evidence is in the ones that flip several."""
    seen: dict[str, Counter[Flip]] = defaultdict(Counter)
    total: dict[str, Counter[Flip]] = defaultdict(Counter)
    for op, clusters in kept.items():
        for host in clusters:
            noisy = sum(s.count for s in host.noisy)
            _add_chances(total[op], host, len(host) + noisy, chances)
            step = max(1, len(host.noisy) // NOISE_FAMILY_SAMPLE)
            asked = host.noisy[::step][:NOISE_FAMILY_SAMPLE]
            weight = noisy / max(sum(s.count for s in asked), 1)
            for sample in asked:
                for flip in nearest_flips(host, sample.transition, sample.universe):
                    seen[op][flip] += sample.count * weight
    return FlipRates(seen, total, counts_own=False)


def _add_chances(total: Counter[Flip], cluster: EffectCluster, transitions: int,
                 chances: _Chances) -> None:
    for flip, n in chances(cluster).items():
        total[flip] += n * transitions


def _seen(singles: Iterable[_Single]) -> dict[str, Counter[Flip]]:
    seen: dict[str, Counter[Flip]] = defaultdict(Counter)
    for single in singles:
        seen[single.operator][single.flip] += single.support
    return seen


def _single_is_noise(single: _Single, rates: FlipRates) -> bool:
    """Whether the rate of ``single``'s flip in the other operators' data explains it, or,
    where those data are too few to show the flip at its own operator's rate (atoms of
    that shape are rare elsewhere), the rate in its own operator's data, itself aside."""
    own = single.operator
    here = rates.seen[own][single.flip] / max(rates.chances[own][single.flip], 1.0)
    elsewhere = sum(c[single.flip] for op, c in rates.chances.items() if op != own)
    rate = rates.rate(single.flip, [single.flip], single.support,
                      own if here * elsewhere >= 1.0 else None)
    expected = NOISE_RATE_SLACK * single.host_support * single.host_chances * rate
    return noise_p_value(single.support, expected) >= NOISE_SIGNIFICANCE


def noise_p_value(observed: int, expected: float) -> float:
    """P(X >= ``observed`` | X >= 1) for X ~ Poisson(``expected``): how likely chance
    makes a cluster this big, given that it was seen at all (a cluster of one
    transition is always as likely as not); 0 when chance cannot make it at all."""
    if expected <= 0.0:
        return 0.0
    below = sum(math.exp(-expected + k * math.log(expected) - math.lgamma(k + 1))
                for k in range(observed))
    return max(0.0, 1.0 - below) / -math.expm1(-expected)


def noise_allowance(expected: float) -> int:
    """The most events chance makes as likely as ``NOISE_SIGNIFICANCE`` where
    ``expected`` are expected (Poisson): how many of them noise explains; 0 when none
    are expected."""
    if expected <= 0.0:
        return 0
    k, term, below = 0, math.exp(-expected), 0.0
    while 1.0 - below - term >= NOISE_SIGNIFICANCE:  # P(X >= k + 1)
        below += term
        k += 1
        term *= expected / k
    return k


def _fold_noise(
    by_op: Mapping[str, list[EffectCluster]],
    unliftable: Mapping[str, Sequence[tuple[Sample, InputError]]],
) -> tuple[dict[str, list[EffectCluster]], FlipRates]:
    """Fold each cluster that noise explains into the larger cluster it is noise of; the
    clusters kept, with the flip rates they were judged by.

    Largest first, a cluster is compared with the clusters kept so far (the empty one
    too: a failure seen through noise shows a small spurious effect). It is noise of a
    host when it needs at most ``NOISE_MAX_FLIPS`` flips to be the host's effect and is
    no bigger than chance makes it: the host's support times, per flip, its rate
    (``FlipRates``) and the number of atoms the host's transitions could flip so,
    Poisson, at ``NOISE_SIGNIFICANCE``. Of several hosts, the one that explains it best
    (the largest expected count) takes it. The rates are measured twice: first on the
    clusters one flip from a larger one (``_flip_rates``), then on all the transitions
    the first fold took for noise (``_family_rates``). Transitions no effect can lift are judged
    apart: where the data show noise (some flip is credibly noise), each is a noisy
    member of the kept cluster it is fewest flips from; elsewhere it is refused as before.
    """
    chances = _Chances()
    first = _fold_noise_with(by_op, _flip_rates(by_op, chances), chances)
    rates = _family_rates(first, chances)
    result = _fold_noise_with(by_op, rates, chances)
    for op, kept in result.items():
        for sample, error in unliftable.get(op, ()):
            if not kept or not rates.noisy:
                raise error  # no noise in sight: an effect this wide is the data's own
            host = min(range(len(kept)), key=lambda i: len(
                nearest_flips(kept[i], sample.transition, sample.universe)))
            kept[host] = _with_noisy(kept[host], (sample,))
    return result, rates


def _fold_noise_with(
    by_op: Mapping[str, list[EffectCluster]], rates: FlipRates, chances: _Chances
) -> dict[str, list[EffectCluster]]:
    """``_fold_noise`` at given flip rates, transitions that cannot be lifted aside."""
    result: dict[str, list[EffectCluster]] = {}
    for op, clusters in by_op.items():
        kept: list[EffectCluster] = []
        for cluster in sorted(clusters, key=lambda c: (-len(c), c.is_empty)):
            # the operator failing is a hypothesis of its own, never another's noise
            host = None if cluster.is_empty else _noise_host(kept, cluster, rates, chances)
            if host is None:
                kept.append(cluster)
                continue
            noisy = tuple(s for s, _ in cluster.members) + cluster.noisy
            kept[host] = _with_noisy(kept[host], noisy)
        result[op] = kept
    return result


def _noise_host(
    kept: Sequence[EffectCluster], cluster: EffectCluster, rates: FlipRates,
    chances: _Chances,
) -> int | None:
    """The index of the kept cluster that explains ``cluster`` as its noise, or None."""
    support = len(cluster)
    best: tuple[float, int] | None = None
    for i, host in enumerate(kept):
        if len(host) <= support:
            continue
        found = _typical_flips(cluster, host)
        if not found or len(found) > NOISE_MAX_FLIPS:
            continue
        expected = NOISE_RATE_SLACK * len(host)
        could = chances(host)
        for flip, k in Counter(found).items():
            rate = rates.rate(flip, found, support)
            expected *= _choose(could.get(flip, 0.0), k) * rate**k
        if noise_p_value(support, expected) >= NOISE_SIGNIFICANCE and (
            best is None or expected > best[0]
        ):
            best = (expected, i)
    return None if best is None else best[1]


def _choose(n: float, k: int) -> float:
    """``n`` choose ``k`` for a mean count ``n``: the ways ``k`` atoms can flip among the
    ``n`` a host's transitions have of that shape (0 where they have fewer than ``k``:
    an atom that cannot flip in the host's transitions does not explain a cluster)."""
    ways = 1.0
    for j in range(k):
        ways *= max(n - j, 0.0)
    return ways / math.factorial(k)


def _with_noisy(cluster: EffectCluster, noisy: tuple[Sample, ...]) -> EffectCluster:
    return EffectCluster(cluster.operator, cluster.effect, cluster.extra, cluster.members,
                         cluster.optional, cluster.noisy + noisy)


def state_indexes(samples: Iterable[Sample]) -> dict[tuple[int, State], StateIndex]:
    """One StateIndex per distinct (world, state), shared by feature extraction."""
    cache: dict[tuple[int, State], StateIndex] = {}
    for sample in samples:
        key = (id(sample.universe), sample.transition.state)
        if key not in cache:
            cache[key] = StateIndex(sample.transition.state, sample.universe)
    return cache
