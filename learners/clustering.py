"""Effect clustering: the transitions of each operator grouped by lifted effect, with
noise folded away (``learners.effect_noise``), subsumed effects folded in and deletes
merged (``learners.effects`` holds the pieces)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import replace

from learners.effect_noise import fold_noise
from learners.effects import (
    EffectCluster,
    Sample,
    effect_key,
    explaining_bindings,
    explains,
    lift_transition,
)
from ltl2pddl.core.rules import Effect
from ltl2pddl.core.symbols import Signature
from ltl2pddl.errors import InputError


def cluster_effects(
    samples: Sequence[Sample], signature: Signature
) -> dict[str, list[EffectCluster]]:
    """Partition samples by operator, then by lifted effect, then fold subsumed ones and
    the ones explained as noise.

    A transition changing more objects than an effect can lift is refused, unless it is
    explained as noise (``fold_noise``): flipped atoms touch objects the action never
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
            key = effect_key(effect, extra)
            groups[key].append((sample, binding))
            shapes[key] = (effect, extra)
        folded[op.name] = [
            EffectCluster(op, shapes[k][0], shapes[k][1], tuple(groups[k])) for k in groups
        ]
    # noise first: a small noisy cluster whose spurious adds are atoms that always hold
    # (room(from)) would otherwise subsume the clean one
    denoised, rates = fold_noise(folded, unliftable)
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
    for cluster in sorted(clusters, key=lambda c: (-len(c), effect_key(c.effect, c.extra))):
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


