"""Kept literals a model's mutual exclusions make redundant, for one start state.

The safe learner keeps depot's ``lift`` with ``¬lifting(x,y)`` beside ``available(x)``
and ``¬on(z,y)`` beside ``clear(y)``: true wherever the rule applies, since a hoist is
either available or lifting one crate, and a surface either clear or under one thing. A
planner cannot see that. Fast Downward turns each such negative condition into one
operator per other value of a variable; on IPC depot the safe domain solved 4 problems of
6 in 60 s where the same domain without its negative conditions solved 5.

An *invariant* here says "at most one of these atoms is true" for every value of its
parameters (Helmert's monotonicity invariants, the ones Fast Downward's translator
synthesises from a domain; this is our own, over a learned model): ``{available(h),
lifting(h, *)}`` for each ``h``, where ``*`` is a *counted* argument, any object. It is
proven by induction from the start state: it holds there, and every outcome of every rule
that adds one of its atoms deletes another of them with the same parameters, one the
precondition requires true (*balanced*), and never adds two of them (*too heavy*). The
search starts from each predicate alone and, where a rule's add is not balanced, tries
adding a part for each atom that rule deletes (as the translator does). The proofs of a
set are joint: a rule adding two atoms of one invariant is refuted where its precondition
holds two atoms another invariant excludes together. Proofs read only the positive
literals and the effects, which pruning never changes: pruning cannot undo them.

A kept literal ``¬Q`` is then redundant when a positive literal ``P`` of the rest of its
rule shares an invariant with it (same parameters) and cannot be ``Q``: a different
predicate, or the same one where the two coinciding makes the rest contradictory. Only
literals over the action's own parameters are candidates (bindings of effect variables are
tried in an order the literals set).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.pruning import prune_rule, with_rules
from ltl2pddl.core.rules import LiftedAtom, Literal, Rule
from ltl2pddl.core.sorts import static_predicates
from ltl2pddl.core.symbols import State

COUNTED = -1
MAX_PARTS = 4
MAX_PARAMETERS = 3
MAX_CANDIDATES = 2000
"""The search's bounds: depot's largest invariant has 4 parts of 1 parameter."""


@dataclass(frozen=True, order=True)
class Part:
    """One predicate of an invariant: ``roles[i]`` is the parameter the i-th argument is,
    or ``COUNTED`` (at most one argument). Each parameter appears once."""

    predicate: str
    roles: tuple[int, ...]

    def parameters(self, args: Sequence[str]) -> tuple[str, ...]:
        """The invariant's parameter values an atom of this part has."""
        width = sum(1 for r in self.roles if r != COUNTED)
        values = [""] * width
        for arg, role in zip(args, self.roles, strict=True):
            if role != COUNTED:
                values[role] = arg
        return tuple(values)


@dataclass(frozen=True)
class Invariant:
    """At most one atom of ``parts`` is true, for each value of the parameters."""

    parts: frozenset[Part]

    def matches(self, atom: LiftedAtom) -> Iterator[tuple[str, ...]]:
        for part in self.parts:
            if part.predicate == atom.predicate and len(part.roles) == len(atom.args):
                yield part.parameters(atom.args)

    def __str__(self) -> str:
        def show(part: Part) -> str:
            args = ",".join("*" if r == COUNTED else f"v{r}" for r in part.roles)
            return f"{part.predicate}({args})"
        return "at most one of {" + ", ".join(show(p) for p in sorted(self.parts)) + "}"


def _canonical(parts: Iterable[Part]) -> frozenset[Part]:
    """``parts`` with their parameters renumbered in the least order: two searches that
    reach one invariant under other numberings see it once."""
    parts = list(parts)
    width = max((sum(1 for r in p.roles if r != COUNTED) for p in parts), default=0)
    best: tuple[Part, ...] | None = None
    for perm in itertools.permutations(range(width)):
        renamed = tuple(sorted(Part(p.predicate, tuple(r if r == COUNTED else perm[r]
                                                      for r in p.roles)) for p in parts))
        if best is None or renamed < best:
            best = renamed
    return frozenset(best or ())


# ------------------------------------------------------------------------ unification


def _find(sub: dict[str, str], v: str) -> str:
    while sub.get(v, v) != v:
        v = sub[v]
    return v


def _unifier(a: LiftedAtom, b: LiftedAtom) -> dict[str, str] | None:
    """The variables to merge for ``a`` and ``b`` to be one atom (all arguments are
    variables, so only a predicate or arity apart keeps them apart)."""
    if a.predicate != b.predicate or len(a.args) != len(b.args):
        return None
    return _merged(zip(a.args, b.args, strict=True))


def _merged(pairs: Iterable[tuple[str, str]]) -> dict[str, str]:
    """Each variable to its class's representative, for the classes ``pairs`` join."""
    sub: dict[str, str] = {}
    for x, y in pairs:
        rx, ry = _find(sub, x), _find(sub, y)
        if rx != ry:
            sub[max(rx, ry)] = min(rx, ry)
    return {v: _find(sub, v) for v in sub}


def _apply(sub: Mapping[str, str], atom: LiftedAtom) -> LiftedAtom:
    return LiftedAtom(atom.predicate, tuple(sub.get(a, a) for a in atom.args))


def _apply_literal(sub: Mapping[str, str], lit: Literal) -> Literal:
    return Literal(_apply(sub, lit.atom), lit.positive, lit.exists)


# ------------------------------------------------------------------------ exclusion


def _excluded(x: LiftedAtom, y: LiftedAtom, invariants: Iterable[Invariant]) -> bool:
    """Whether an invariant excludes ``x`` and ``y`` both true, were they distinct."""
    for inv in invariants:
        px = set(inv.matches(x))
        if px and any(p in px for p in inv.matches(y)):
            return True
    return False


def _contradictory(literals: Sequence[Literal], invariants: Sequence[Invariant],
                   depth: int = 1) -> bool:
    """Whether no reachable state satisfies ``literals``: one literal of both signs, or two
    positive atoms an invariant excludes (when they are one atom only by merging
    variables, whether the merged conjunction is contradictory, ``depth`` merges deep)."""
    plain = [lit for lit in literals if not lit.exists]
    positive = {lit.atom for lit in plain if lit.positive}
    if any(not lit.positive and lit.atom in positive for lit in plain):
        return True
    for x, y in itertools.combinations(sorted(positive), 2):
        if not _excluded(x, y, invariants):
            continue
        merge = _unifier(x, y)
        if merge is None:
            return True
        if depth > 0 and _contradictory([_apply_literal(merge, lit) for lit in literals],
                                        invariants, depth - 1):
            return True
    return False


# ------------------------------------------------------------------------ the proofs


def _at_start(inv: Invariant, start: State) -> bool:
    seen: dict[tuple[str, ...], object] = {}
    for atom in start:
        for values in inv.matches(LiftedAtom(atom.predicate, atom.args)):
            if seen.setdefault(values, atom) != atom:
                return False
    return True


def _positive(rule: Rule) -> list[Literal]:
    return [lit for lit in rule.precondition if lit.positive and not lit.exists]


def _unbalanced(inv: Invariant, rule: Rule) -> Iterator[tuple[LiftedAtom, tuple[str, ...]]]:
    """The adds of ``rule`` that no delete of a required atom balances."""
    required = {lit.atom for lit in _positive(rule)}
    for outcome in rule.outcomes:
        if outcome.probability <= 0:
            continue
        for atom in outcome.effect.add:
            if atom in required:  # true already: it stays the one
                continue
            for values in inv.matches(atom):
                if not any(d in required and values in set(inv.matches(d))
                           for d in outcome.effect.delete if d != atom):
                    yield atom, values


def _too_heavy(inv: Invariant, rule: Rule, invariants: Sequence[Invariant]) -> bool:
    """Whether an outcome may add two atoms of ``inv`` with the same parameters."""
    positive = _positive(rule)
    for outcome in rule.outcomes:
        if outcome.probability <= 0:
            continue
        added = [(atom, values) for atom in sorted(outcome.effect.add)
                 for values in inv.matches(atom)]
        for (a, va), (b, vb) in itertools.combinations(added, 2):
            merge = _merged(zip(va, vb, strict=True))
            if _apply(merge, a) == _apply(merge, b):
                continue
            if not _contradictory([_apply_literal(merge, lit) for lit in positive],
                                  invariants):
                return True
    return False


def _extensions(inv: Invariant, rule: Rule, values: tuple[str, ...]) -> Iterator[Invariant]:
    """``inv`` with a part for an atom ``rule`` deletes and requires, over ``values``."""
    if len(set(values)) < len(values) or len(inv.parts) >= MAX_PARTS:
        return
    required = {lit.atom for lit in _positive(rule)}
    for outcome in rule.outcomes:
        for atom in sorted(outcome.effect.delete & required):
            if not set(values) <= set(atom.args):
                continue
            roles = [values.index(a) if a in values else COUNTED for a in atom.args]
            if roles.count(COUNTED) > 1 or any(roles.count(i) != 1
                                               for i in range(len(values))):
                continue
            part = Part(atom.predicate, tuple(roles))
            if part not in inv.parts:
                yield Invariant(_canonical(inv.parts | {part}))


def invariants(model: LearnedModel, start: State) -> tuple[Invariant, ...]:
    """The invariants proven for ``model`` from ``start``."""
    static = static_predicates(model)
    seeds = []
    for predicate in model.signature.predicates:
        if predicate.name in static:
            continue
        n = len(predicate.types)
        if n <= MAX_PARAMETERS:
            seeds.append(Part(predicate.name, tuple(range(n))))
        for counted in range(n):
            if n - 1 <= MAX_PARAMETERS:
                roles = [i if i < counted else i - 1 for i in range(n)]
                roles[counted] = COUNTED
                seeds.append(Part(predicate.name, tuple(roles)))
    queue = deque(Invariant(_canonical([s])) for s in seeds)
    seen = set(queue)
    balanced: list[Invariant] = []
    while queue and len(seen) <= MAX_CANDIDATES:
        inv = queue.popleft()
        if not _at_start(inv, start):
            continue
        gaps = [(rule, values) for rule in model.rules
                for _, values in _unbalanced(inv, rule)]
        if not gaps:
            balanced.append(inv)
            continue
        rule, values = gaps[0]  # every gap must close: extend for the first
        for child in _extensions(inv, rule, values):
            if child not in seen:
                seen.add(child)
                queue.append(child)
    # too heavy, jointly: drop what the others cannot refute until none is dropped
    proven = balanced
    while True:
        kept = [inv for inv in proven
                if not any(_too_heavy(inv, rule, proven) for rule in model.rules)]
        if len(kept) == len(proven):
            return tuple(kept)
        proven = kept


# ------------------------------------------------------------------------ pruning


def _redundant(lit: Literal, rest: Sequence[Literal], proven: Sequence[Invariant]) -> bool:
    if lit.positive or lit.exists:
        return False
    for other in rest:
        if not other.positive or other.exists or not _excluded(other.atom, lit.atom, proven):
            continue
        merge = _unifier(other.atom, lit.atom)
        if merge is None:
            return True
        if _contradictory([_apply_literal(merge, x) for x in rest], proven):
            return True
    return False


def without_mutex_implied(model: LearnedModel, start: State) -> LearnedModel:
    """``model`` without the kept negative literals its invariants imply from ``start``;
    the model itself when there are none."""
    if not any(not lit.positive for rule in model.rules for lit in rule.kept_for_safety):
        return model
    proven = invariants(model, start)
    if not proven:
        return model
    return with_rules(model, [prune_rule(rule, lambda lit, rest: _redundant(lit, rest, proven))
                              for rule in model.rules])


__all__ = ["COUNTED", "Invariant", "Part", "invariants", "without_mutex_implied"]
