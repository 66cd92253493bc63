"""Effect clusters seen through noise: which small clusters are a larger one's flipped atoms.

Observed states can be noisy (a labelling function that misses or hallucinates atoms;
see ``ltl2pddl.data.noise``): a transition then shows its effect plus the atoms that
flipped, and one effect splits into a large cluster and many small ones, each a rule the
planner could exploit (a block made free out of thin air). ``fold_noise`` folds a small
cluster into a larger one when the data explain it as that cluster's transitions seen
through flipped atoms: the flips it needs are seen as often elsewhere (in other
clusters, of any operator, where they are one flip away from a larger cluster), so
that the cluster is no bigger than chance would make it. Its transitions become the
host's *noisy* members: positives of the host's precondition under their nearest
binding (``learners.labels``). On clean data no flip is seen anywhere (or too few to
tell from an effect, ``NOISE_MIN_EVIDENCE``), so nothing is folded as noise, and a rare
effect seen more often than its flips explain (Room's key pickup) stays a cluster of
its own.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

from learners.effects import EffectCluster, Sample
from ltl2pddl.core.rules import Effect, LiftedAtom
from ltl2pddl.core.symbols import Atom, Transition, Universe
from ltl2pddl.data.noise import ground_atoms
from ltl2pddl.errors import InputError

NOISE_MAX_FLIPS = 16
"""The most flipped atoms a cluster may need to be explained as a larger one's noise."""
NOISE_SIGNIFICANCE = 1e-3
"""A cluster bigger than its flips explain with this probability is an effect of its own."""
NOISE_NORMAL_FROM = 100.0
"""Past this many expected events, ``noise_allowance`` takes the normal approximation."""
NOISE_NORMAL_QUANTILE = 3.09
"""The standard normal's quantile at 1 - ``NOISE_SIGNIFICANCE``."""
NOISE_RATE_SLACK = 2.0
"""How far above its estimate a cluster's expected count under noise may be: a flip's
rate pools the atoms of its shape, true in some states and false in others, which noise
flips at different rates, so the estimate can be off by about the share of either."""
NOISE_RATE_HOSTS = 8
"""The largest clusters of each operator against which flip rates are measured."""
NOISE_SAMPLE = 25
"""How many members of a cluster are asked for its flips against a host."""
NOISE_MIN_EVIDENCE = 20
"""The fewest transitions one flip from a larger cluster (credibly noise) for the data to
be read as noisy at all. With fewer, chance explains any pattern of small clusters, and
the clean reading, one deterministic effect whose parts are sometimes already true (or
deletes already false), is preferred: a pointer that comes from B deletes ``AtB()``,
which two transitions in thirty show, is an effect, not two flips."""
NOISE_FAMILY_SAMPLE = 400
"""How many of a cluster's noisy transitions are asked for their flips, to measure rates."""


Flip = tuple[str, str, str, tuple[bool, ...]]
"""The shape of one atom a transition shows against an effect's prediction, as noise
would flip it: ``"+"`` (there, not predicted) or ``"-"`` (predicted, or required as a
delete, but not there); whether the effect adds it (``"add"``), deletes it (``"del"``)
or leaves it alone (``""``), since noise flips atoms that hold and atoms that do not at
different rates, and an added atom holds after, a deleted one before; and, for an atom
left alone, its predicate and which of its arguments the action names (whether its
atoms usually hold depends on them). Flips are counted across operators by shape, since
noise does not depend on the action."""


class Tally(defaultdict[Flip, float]):
    """Weighted counts of flips (Counter's, with float weights)."""

    def __init__(self) -> None:
        super().__init__(float)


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
    return nearest(cluster, t, universe)[0]


def nearest_binding(cluster: EffectCluster, t: Transition,
                    universe: Universe) -> dict[str, str] | None:
    """The binding under which ``cluster``'s effect is fewest flips from ``t`` (None when
    there are too few objects for a one-to-one binding): the one a noisy member had."""
    return nearest(cluster, t, universe)[1]


def nearest(cluster: EffectCluster, t: Transition,
            universe: Universe) -> tuple[list[Flip], dict[str, str] | None]:
    """``nearest_flips`` with the binding that gives them."""
    params = [v for v, _ in cluster.parameters[: cluster.operator.arity]]
    base = dict(zip(params, t.action.args, strict=True))
    named = set(t.action.args)
    touched = {o for a in t.added | t.deleted for o in a.args}
    domains = []
    for _, type_name in cluster.extra:
        objects = [o for o in universe.of_type(type_name) if o not in named]
        domains.append([o for o in objects if o in touched] or objects)
    best: list[Flip] | None = None
    chosen: dict[str, str] | None = None
    for combo in itertools.product(*domains):
        if len(set(combo)) < len(combo):
            continue
        binding = {**base, **{v: o for (v, _), o in zip(cluster.extra, combo, strict=True)}}
        found = flips(cluster.effect, cluster.optional, t, binding)
        if best is None or len(found) < len(best):
            best, chosen = found, binding
            if not best:
                break
    if best is None:
        # no one-to-one binding (too few objects): nothing the effect says can be checked
        return [("-", "", "", ())] * (NOISE_MAX_FLIPS + 1), None
    return best, chosen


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
        self._means: dict[int, tuple[object, dict[Flip, float], dict[Flip, float]]] = {}

    def __call__(self, cluster: EffectCluster) -> dict[Flip, float]:
        """The weighted chances (see ``of``): what a flip's rate multiplies."""
        return self._mean(cluster)[1]

    def atoms(self, cluster: EffectCluster) -> dict[Flip, float]:
        """The number of atoms of each shape, unweighted: the ways to choose k of them."""
        return self._mean(cluster)[2]

    def _mean(self, cluster: EffectCluster
              ) -> tuple[object, dict[Flip, float], dict[Flip, float]]:
        # by members, which a cluster keeps when it gains noisy ones
        cached = self._means.get(id(cluster.members))
        if cached is None:
            weights, counts = Tally(), Tally()
            asked = _asked(cluster)
            for sample, _ in asked:
                w, n = self.of(sample)
                for flip, x in w.items():
                    weights[flip] += x
                for flip, x in n.items():
                    counts[flip] += x
            # the members are held with the answer, so that their id is not reused
            cached = self._means[id(cluster.members)] = (
                cluster.members, {f: x / len(asked) for f, x in weights.items()},
                {f: x / len(asked) for f, x in counts.items()})
        return cached

    def of(self, sample: Sample) -> tuple[Tally, Tally]:
        """The chances in one transition, its change taken as its effect's.

        An atom the change leaves alone is a full chance where it holds (noise drops a
        true atom at the drop rate) and a fraction of one where it does not: noise adds
        about as many atoms as it drops, spread over the many false ones, so a false
        atom appears at the drop rate times |true| / |false|. Counting both alike made
        the rate of a shape that mostly holds (transport's ``parked(v,p)`` in ``load``)
        look a third of what it is, diluted by the shape's false atoms elsewhere, and
        a cluster that noise explains (a load whose state lost ``parked(v,p)``) read as
        an effect of its own."""
        atoms = self._atoms.get(id(sample.universe))
        if atoms is None:
            atoms = self._atoms[id(sample.universe)] = list(ground_atoms(sample.universe))
        t = sample.transition
        named = set(t.action.args)
        added, deleted = t.added, t.deleted
        false = max(len(atoms) - len(t.state), 1)
        appear = min(1.0, len(t.state) / false)
        weights, counts = Tally(), Tally()
        for atom in atoms:
            if atom in added:
                shapes = [_shape("-", "add", atom, named)]
                weight = 1.0
            elif atom in deleted:
                shapes = [_shape("-", "del", atom, named), _shape("+", "del", atom, named)]
                weight = 1.0
            else:
                shapes = [_shape("+", "", atom, named), _shape("-", "", atom, named)]
                weight = 1.0 if atom in t.state else appear
            for shape in shapes:
                weights[shape] += weight
                counts[shape] += 1
        return weights, counts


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

    seen: Mapping[str, Mapping[Flip, float]]
    chances: Mapping[str, Mapping[Flip, float]]
    counts_own: bool = True
    """Whether a cluster one flip away is in ``seen`` (measured before any fold), so that
    the rate for judging it must leave it out; measured on the transitions a fold took
    for noise, a cluster is in ``seen`` only if already judged noise on other evidence."""

    def rate(self, flip: Flip, own: Sequence[Flip], support: int,
             leave_out: str | None = None, *, smooth: bool = True) -> float:
        """The rate of ``flip``, leaving out the cluster being judged (``own`` flips,
        ``support``, where ``counts_own``), so that no cluster is the evidence of its own
        noise, or all the data of operator ``leave_out``, then unsmoothed. ``smooth=False``
        gives the plain estimate, for the completion's allowances (``misread``,
        ``mimicked``), where half a sighting over few chances could pass 1.

        Where the data show noise at all, a flip never seen alone gets half a sighting:
        with thousands of shapes some are never seen alone by chance, and a rate of 0
        would make a noisy transition that flipped one of them an effect of its own. Clean
        data show none, so nothing is smoothed and nothing is noise.
        """
        seen = sum(c.get(flip, 0.0) for op, c in self.seen.items() if op != leave_out)
        chances = sum(c.get(flip, 0.0) for op, c in self.chances.items() if op != leave_out)
        if self.counts_own and leave_out is None and list(own) == [flip]:
            seen -= support
        if not chances:
            return 0.0
        smoothing = 0.5 if smooth and self.noisy and leave_out is None else 0.0
        return (max(seen, 0) + smoothing) / chances

    @cached_property
    def evidence(self) -> float:
        """How many transitions the flips credibly noise stand for."""
        return sum(n for c in self.seen.values() for n in c.values())

    @property
    def noisy(self) -> bool:
        """Whether any flip is credibly noise."""
        return self.evidence > 0

    def mimicked(self, effect: Effect, optional: frozenset[LiftedAtom],
                 parameters: frozenset[str]) -> float:
        """The chance that noise makes a failure of the action look like ``effect``: each
        atom it must delete (``optional`` ones aside) missing after, each it adds
        appearing, all left alone by the failure (``parameters``: the variables the
        action names). A failed unlock whose successor lost ``locked(k)`` reads as a
        successful unlock from a state where unlocking was impossible; where failures
        outnumber successes, such pseudo-successes are a sizeable share of them."""
        if effect.is_empty():
            return 0.0
        chance = 1.0
        for sign, atoms in (("-", effect.delete - optional - effect.add), ("+", effect.add)):
            for atom in atoms:
                named = tuple(a in parameters for a in atom.args)
                chance *= min(1.0, self.rate((sign, "", atom.predicate, named), (), 0,
                                             smooth=False))
        return chance

    def misread(self, predicate: str, named: tuple[bool, ...]) -> float:
        """An upper bound on the chance that one observed state is wrong about an atom of
        ``predicate`` the effect leaves alone: either flip shape's rate, each of which
        pools a flip in the state before with one in the state after."""
        return min(1.0, self.rate(("+", "", predicate, named), (), 0, smooth=False)
                   + self.rate(("-", "", predicate, named), (), 0, smooth=False))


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
    total: dict[str, Tally] = defaultdict(Tally)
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
    seen: dict[str, Tally] = defaultdict(Tally)
    total: dict[str, Tally] = defaultdict(Tally)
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


def _add_chances(total: Tally, cluster: EffectCluster, transitions: int,
                 chances: _Chances) -> None:
    for flip, n in chances(cluster).items():
        total[flip] += n * transitions


def _seen(singles: Iterable[_Single]) -> dict[str, Tally]:
    seen: dict[str, Tally] = defaultdict(Tally)
    for single in singles:
        seen[single.operator][single.flip] += single.support
    return seen


def _single_is_noise(single: _Single, rates: FlipRates) -> bool:
    """Whether the rate of ``single``'s flip in the other operators' data explains it, or,
    where those data are too few to show the flip at its own operator's rate (atoms of
    that shape are rare elsewhere), the rate in its own operator's data, itself aside."""
    own = single.operator
    here = (rates.seen.get(own, {}).get(single.flip, 0.0)
            / max(rates.chances.get(own, {}).get(single.flip, 0.0), 1.0))
    elsewhere = sum(c.get(single.flip, 0.0) for op, c in rates.chances.items() if op != own)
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
    if expected > NOISE_NORMAL_FROM:
        # exp(-expected) underflows past about 745, and the sum below would never reach
        # 1 - NOISE_SIGNIFICANCE; the Poisson is as good as normal long before
        return math.ceil(expected + NOISE_NORMAL_QUANTILE * math.sqrt(expected))
    k, term, below = 0, math.exp(-expected), 0.0
    while 1.0 - below - term >= NOISE_SIGNIFICANCE:  # P(X >= k + 1)
        below += term
        k += 1
        term *= expected / k
    return k


def fold_noise(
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
    initial = _flip_rates(by_op, chances)
    if initial.evidence < NOISE_MIN_EVIDENCE:
        for samples in unliftable.values():
            if samples:
                raise samples[0][1]
        return {op: list(clusters) for op, clusters in by_op.items()}, FlipRates({}, {})
    first = _fold_noise_with(by_op, initial, chances)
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
    """``fold_noise`` at given flip rates, transitions that cannot be lifted aside."""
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
        could, atoms = chances(host), chances.atoms(host)
        for flip, k in Counter(found).items():
            rate = rates.rate(flip, found, support)
            # k of the shape's atoms, each at the rate times its mean weight
            n = atoms.get(flip, 0.0)
            each = rate * could.get(flip, 0.0) / n if n else 0.0
            expected *= _choose(n, k) * each**k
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


