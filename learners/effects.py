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

Observed states can be noisy; ``learners.effect_noise`` tells their flipped atoms from
effects, and ``learners.clustering`` puts the pieces together.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

from ltl2pddl.core.rules import Effect, LiftedAtom, StateIndex
from ltl2pddl.core.symbols import Atom, OperatorSignature, State, Transition, Universe
from ltl2pddl.errors import InputError

if TYPE_CHECKING:
    from learners.effect_noise import FlipRates

MAX_EFFECT_VARIABLES = 4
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
    """Transitions the effect explains only up to flipped atoms (``fold_noise``):
    positives under their nearest binding (``learners.labels``)."""
    noise: FlipRates | None = field(default=None, compare=False)
    """The flip rates the data show, where they show noise (None on clean data): what
    the precondition's completion may allow for (``learners.labels.read_through_noise``)."""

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
        key = effect_key(effect, extra)
        if best is None or key < best[0]:
            binding = dict(zip(params, t.action.args, strict=True))
            binding.update({mapping[o]: o for o in order})
            best = (key, effect, tuple(extra), binding)
    assert best is not None
    return best[1], best[2], best[3]


def _lift(atoms: Iterable[Atom], mapping: Mapping[str, str]) -> frozenset[LiftedAtom]:
    return frozenset(LiftedAtom(a.predicate, tuple(mapping[o] for o in a.args)) for a in atoms)


def effect_key(effect: Effect, extra: Sequence[tuple[str, str]]) -> tuple[str, ...]:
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


def state_indexes(samples: Iterable[Sample]) -> dict[tuple[int, State], StateIndex]:
    """One StateIndex per distinct (world, state), shared by feature extraction."""
    cache: dict[tuple[int, State], StateIndex] = {}
    for sample in samples:
        key = (id(sample.universe), sample.transition.state)
        if key not in cache:
            cache[key] = StateIndex(sample.transition.state, sample.universe)
    return cache
