"""Seeded formula generators: the paper's three task families, and random formulas for tests.

Every generator takes its own ``random.Random`` (or a seed), never the global one, so a list of
tasks is reproducible from its seed alone and independent of what else ran before.

Task families, over a list of subgoal atoms (``a, b, c`` below stand for distinct atoms):

* ``sequential``: ``F(a & F(b & F(c & F d)))``, visiting 2-5 subgoals in order;
* ``or_sequential``: ``seq1 | seq2 | ...``, 2-4 sequential terms of 1-3 subgoals each;
* ``recursive`` (depth 1-3), from the grammar
  ``rec = rec & phi | phi``, ``phi = F(p & phi) | F p``, ``p = a | (a | b)``,
  each alternative chosen uniformly; the depth bounds both recursions: at depth 1 ``rec`` and
  ``phi`` must take their non-recursive alternative.

And ``ltlf`` (not the paper's; ``LTLF_FAMILY``), read under LTLf: one of ``F a & G !b``,
``!a U (b & F c)``, ``F a & G(b -> X c)``, ``F(a & X F b) & G !c`` over distinct atoms, so
that checks against BFS cover ``G``, ``U`` and ``X`` on finite traces.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import EngineError, InputError, UnknownName
from ltl2pddl.ltl.formula import (
    FALSE,
    TRUE,
    Always,
    And,
    Equiv,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Semantics,
    StrongRelease,
    Until,
    WeakNext,
    WeakUntil,
    check_semantics,
    conj,
    disj,
    is_cosafe,
)

Family = Literal["sequential", "or_sequential", "recursive", "ltlf"]
FAMILIES: tuple[Family, ...] = ("sequential", "or_sequential", "recursive")
"""The paper's families (co-safe)."""
LTLF_FAMILY: Family = "ltlf"


@dataclass(frozen=True)
class Task:
    """One sampled instruction: the tree, its text (``parse_formula(text) == formula``)."""

    family: Family
    formula: Formula
    text: str
    semantics: Semantics = "cosafe"


ROOM_SUBGOAL = "At"
"""The Room predicate the task samplers and benchmarks use for subgoals by default.

``At(X)``, not ``Visited(X)``: no rule deletes ``Visited``, so ``F(Visited(a) & F Visited(b))``
is satisfied by visiting b first and the sequential families would order nothing (see
:mod:`ltl2pddl.ltl.monotone`). ``At`` becomes false when the agent leaves, so a sequence over
it is an order. Pass ``predicate="Visited"`` to :func:`room_subgoals` for the paper's
original atoms (which UP's PDDL3 route can express, as the order does not matter there).
"""


def room_subgoals(rooms: Sequence[str], predicate: str = ROOM_SUBGOAL) -> list[Atom]:
    """The subgoal atoms ``predicate(r)`` for each room, e.g. ``At(r1) .. At(r16)``."""
    return [Atom(predicate, (room,)) for room in rooms]


def _rng(seed: int | random.Random) -> random.Random:
    return seed if isinstance(seed, random.Random) else random.Random(seed)


def _pick(rng: random.Random, atoms: Sequence[Atom], k: int) -> list[Atom]:
    """``k`` subgoals: distinct when there are enough atoms, else never the same twice in a
    row (``F(a & F a)`` is just ``F a``)."""
    if not atoms:
        raise InputError("need at least one subgoal atom")
    if k <= len(atoms):
        return rng.sample(list(atoms), k)
    if len(atoms) == 1:
        raise InputError(f"cannot sample {k} successive distinct subgoals from one atom")
    out = [rng.choice(atoms)]
    while len(out) < k:
        out.append(rng.choice([a for a in atoms if a != out[-1]]))
    return out


def sequence(atoms: Sequence[Atom]) -> Formula:
    """``F(a & F(b & F c))``: the subgoals in this order."""
    if not atoms:
        raise InputError("a sequence needs at least one subgoal")
    formula: Formula = Eventually(Prop(atoms[-1]))
    for atom in reversed(atoms[:-1]):
        formula = Eventually(And((Prop(atom), formula)))
    return formula


def sample_sequential(
    atoms: Sequence[Atom], seed: int | random.Random, lengths: tuple[int, int] = (2, 5)
) -> Task:
    rng = _rng(seed)
    formula = sequence(_pick(rng, atoms, rng.randint(*lengths)))
    return Task("sequential", formula, str(formula))


def sample_or_sequential(
    atoms: Sequence[Atom],
    seed: int | random.Random,
    terms: tuple[int, int] = (2, 4),
    lengths: tuple[int, int] = (1, 3),
) -> Task:
    rng = _rng(seed)
    parts = [sequence(_pick(rng, atoms, rng.randint(*lengths))) for _ in range(rng.randint(*terms))]
    formula = Or(tuple(parts))
    return Task("or_sequential", formula, str(formula))


def sample_recursive(
    atoms: Sequence[Atom], seed: int | random.Random, depths: tuple[int, int] = (1, 3)
) -> Task:
    rng = _rng(seed)
    depth = rng.randint(*depths)

    def p() -> Formula:
        if rng.random() < 0.5 or len(atoms) < 2:
            return Prop(rng.choice(atoms))
        a, b = rng.sample(list(atoms), 2)
        return Or((Prop(a), Prop(b)))

    def phi(d: int) -> Formula:
        if d > 1 and rng.random() < 0.5:
            return Eventually(And((p(), phi(d - 1))))
        return Eventually(p())

    def rec(d: int) -> Formula:
        if d > 1 and rng.random() < 0.5:
            return conj(rec(d - 1), phi(depth))
        return phi(depth)

    if not atoms:
        raise InputError("need at least one subgoal atom")
    formula = rec(depth)
    return Task("recursive", formula, str(formula))


def sample_ltlf(atoms: Sequence[Atom], seed: int | random.Random) -> Task:
    """One task of the ``ltlf`` family (module docstring)."""
    rng = _rng(seed)
    a, b, c = (Prop(x) for x in _pick(rng, atoms, 3))
    shapes = (
        lambda: conj(Eventually(a), Always(Not(b))),
        lambda: Until(Not(a), conj(b, Eventually(c))),
        lambda: conj(Eventually(a), Always(Implies(b, Next(c)))),
        lambda: conj(Eventually(conj(a, Next(Eventually(b)))), Always(Not(c))),
    )
    formula = rng.choice(shapes)()
    return Task("ltlf", formula, str(formula), "ltlf")


def sample_tasks(
    family: Family, atoms: Sequence[Atom], n: int, seed: int
) -> list[Task]:
    """``n`` tasks of one family; the same arguments always give the same list."""
    samplers: dict[str, Callable[[Sequence[Atom], random.Random], Task]] = {
        "sequential": sample_sequential,
        "or_sequential": sample_or_sequential,
        "recursive": sample_recursive,
        "ltlf": sample_ltlf,
    }
    if family not in samplers:
        raise UnknownName(f"unknown task family {family!r}; use one of: "
                          f"{', '.join((*FAMILIES, LTLF_FAMILY))}")
    rng = random.Random(seed)
    return [samplers[family](atoms, rng) for _ in range(n)]


# --------------------------------------------------------------------------------------------
# Random formulas (for cross-checks)

_UNARY: tuple[Callable[[Formula], Formula], ...] = (Not, Next, WeakNext, Eventually, Always)
_BINARY: tuple[Callable[[Formula, Formula], Formula], ...] = (
    Until, Release, WeakUntil, StrongRelease, Implies, Equiv,
)


def random_formula(rng: random.Random, atoms: Sequence[Atom], size: int) -> Formula:
    """A formula with about ``size`` operators and leaves, using every operator we parse."""
    if size <= 1:
        roll = rng.random()
        if roll < 0.05:
            return TRUE
        if roll < 0.08:
            return FALSE
        return Prop(rng.choice(atoms))
    kind = rng.random()
    if kind < 0.4:
        return rng.choice(_UNARY)(random_formula(rng, atoms, size - 1))
    left = rng.randint(1, size - 2) if size > 2 else 1
    right = max(1, size - 1 - left)
    a, b = random_formula(rng, atoms, left), random_formula(rng, atoms, right)
    if kind < 0.6:
        return rng.choice((conj, disj))(a, b)
    return rng.choice(_BINARY)(a, b)


def random_formulas(
    atoms: Sequence[Atom],
    n: int,
    seed: int,
    semantics: Semantics = "ltlf",
    sizes: tuple[int, int] = (2, 9),
    max_tries: int = 100,
) -> list[Formula]:
    """``n`` distinct random formulas over ``atoms``; for ``"cosafe"`` only co-safe ones.

    Our own generator rather than Spot's ``randltl``: it produces exactly our tree (strong and
    weak next, ``W``/``M``, implications), and filtering for co-safety uses the same check
    that :func:`~ltl2pddl.ltl.formula.parse_formula` applies.
    """
    semantics = check_semantics(semantics)
    rng = random.Random(seed)
    found: dict[Formula, None] = {}
    tries = 0
    while len(found) < n:
        tries += 1
        if tries > max_tries * n:
            raise EngineError(f"only {len(found)} distinct formulas after {tries} tries")
        formula = random_formula(rng, atoms, rng.randint(*sizes))
        if formula in found or (semantics == "cosafe" and not is_cosafe(formula)):
            continue
        found[formula] = None
    return list(found)


__all__ = [
    "FAMILIES",
    "Family",
    "ROOM_SUBGOAL",
    "Task",
    "random_formula",
    "random_formulas",
    "room_subgoals",
    "sample_or_sequential",
    "sample_recursive",
    "sample_sequential",
    "sample_tasks",
    "sequence",
]
