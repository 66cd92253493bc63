"""Where the Reacher's five balls lie, and which must be visited before which.

Both are pure data (frozen, hashable, validated on construction), so that a world, a
picture and a saved experiment can refer to the same set-up without copying it, and a
mistake in one (an unknown colour, a cycle, two balls on top of each other) is refused
where it is written rather than discovered as a skill that never succeeds. Nothing here
imports PyBullet: planning over the Reacher's symbols stays light.

The ball geometry is stated against the arm of ``skills.reacher.arm`` (links of 0.10 and
0.11 m, so the fingertip reaches 0.21 m from the shoulder); ``tests/test_reacher_world.py``
checks that the annulus below lies inside that reach.
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from ltl2pddl.errors import EngineError, InputError, UnknownName

COLOURS: tuple[str, ...] = ("green", "red", "blue", "yellow", "white")
"""The paper's five balls, in the order atoms, operators and layouts list them."""

RGBA: dict[str, tuple[float, float, float, float]] = {
    "green": (0.1, 0.75, 0.2, 1.0),
    "red": (0.9, 0.1, 0.1, 1.0),
    "blue": (0.1, 0.25, 0.95, 1.0),
    "yellow": (0.95, 0.85, 0.05, 1.0),
    "white": (0.97, 0.97, 0.97, 1.0),
}

BALL_INNER = 0.08
"""Balls lie at least this far (m) from the shoulder. Nearer in, the elbow folds past 2.5
rad and small Cartesian errors need large joint motions."""
BALL_OUTER = 0.18
"""... and at most this far: 3 cm short of full stretch (0.21 m), where the arm is
singular and the analytic IK's elbow angle is ill-conditioned."""
VISIT_RADIUS = 0.02
"""A fingertip centre within 2 cm of a ball's centre is at the ball (the fingertip's 1 cm
sphere then overlaps the drawn ball)."""
MIN_SEPARATION = 0.07
"""Centres at least 7 cm apart: 3 cm of floor between any two visit zones, so the arm,
which brakes only near its target, is at speed whenever it crosses another ball."""
STOP_SPEED = 0.02
"""m/s. A visit registers only while the fingertip moves slower than this. Measured with
the IK + PD controller: of 1200 reaches, 257 crossed another ball's visit zone, never
slower than 0.33 m/s there (5th percentile 0.46 m/s), so a crossing is 16 times too fast
to count; every settled arrival ends below 0.01 m/s (``SETTLE_SPEED``)."""


def title(colour: str) -> str:
    """``"red"`` -> ``"Red"``: how a colour appears in atom and operator names."""
    return colour[:1].upper() + colour[1:]


def check_colour(colour: object, where: str = "") -> str:
    """``colour`` if it names a ball, else an ``UnknownName`` naming it (``where`` it was
    found, e.g. "required by green") and listing the valid ones."""
    if not isinstance(colour, str) or colour not in COLOURS:
        place = f" {where}" if where else ""
        raise UnknownName(f"unknown ball {colour!r}{place}; the balls are {', '.join(COLOURS)}")
    return colour


def _not_a_string(ball: object, before: object) -> None:
    """``{"green": "red"}`` would otherwise read as green needing r, e and d."""
    if isinstance(before, str):
        raise InputError(f"the prerequisites of {ball} must be a list of colours, got the "
                         f"string {before!r}")


def _rank(colour: str) -> int:
    return COLOURS.index(colour)


@dataclass(frozen=True)
class Precedences:
    """Which balls must have been visited before a visit to another one counts.

    ``requires`` lists ``(ball, prerequisites)``; a visit to ``ball`` registers only once
    every prerequisite has been visited (so, through them, their own prerequisites too).
    Entries are normalised in ``__post_init__`` (colour order, no empty or repeated
    prerequisites) so that equal relations compare and hash equal however they were
    written. Unknown colours and cycles are refused, naming them: a cycle would lock its
    balls for ever. Build one from a mapping with ``Precedences.of({"green": ["red"]})``.
    """

    requires: tuple[tuple[str, tuple[str, ...]], ...] = ()

    def __post_init__(self) -> None:
        merged: dict[str, set[str]] = {}
        try:
            entries = list(self.requires)
        except TypeError:
            raise InputError(f"precedences must be (ball, prerequisites) pairs, got "
                             f"{self.requires!r}") from None
        for entry in entries:
            if not isinstance(entry, tuple | list) or len(entry) != 2:
                raise InputError(f"precedence {entry!r} must be a (ball, prerequisites) pair")
            ball, before = entry
            check_colour(ball, "in the precedences")
            _not_a_string(ball, before)
            for other in before:
                check_colour(other, f"required by {ball}")
            merged.setdefault(ball, set()).update(before)
        normal = tuple((b, tuple(sorted(merged[b], key=_rank)))
                       for b in sorted(merged, key=_rank) if merged[b])
        object.__setattr__(self, "requires", normal)
        cycle = self._cycle()
        if cycle:
            raise InputError("the precedences have a cycle: " + " -> ".join(cycle)
                             + "; each of these balls needs the next one visited first, so "
                             "none could ever be visited")

    @classmethod
    def of(cls, mapping: Mapping[str, Iterable[str]]) -> Precedences:
        """From ``{ball: prerequisites}``, e.g. ``{"green": ["red"]}``."""
        for ball, before in mapping.items():
            _not_a_string(ball, before)
        return cls(tuple((ball, tuple(before)) for ball, before in mapping.items()))

    @classmethod
    def default(cls) -> Precedences:
        """The paper's table: green needs red, yellow needs blue."""
        return cls.of({"green": ["red"], "yellow": ["blue"]})

    @classmethod
    def none(cls) -> Precedences:
        """Every ball counts at once (for measuring the controller alone)."""
        return cls()

    @classmethod
    def random(cls, seed: int | None = None, edge_probability: float = 0.3) -> Precedences:
        """A seeded random DAG: the balls in a random order, each later ball requiring
        each earlier one with ``edge_probability``. Edges only point forward in the
        order, so the result is acyclic by construction (and validated all the same)."""
        if not 0.0 <= edge_probability <= 1.0:
            raise InputError(f"edge_probability must lie in [0, 1], got {edge_probability!r}")
        rng = random.Random(seed)
        order = list(COLOURS)
        rng.shuffle(order)
        mapping: dict[str, list[str]] = {}
        for i, ball in enumerate(order):
            mapping[ball] = [b for b in order[:i] if rng.random() < edge_probability]
        return cls.of(mapping)

    def prerequisites(self, ball: str) -> tuple[str, ...]:
        check_colour(ball)
        return dict(self.requires).get(ball, ())

    def unlocked(self, ball: str, visited: Iterable[str]) -> bool:
        """Whether a visit to ``ball`` counts once the balls in ``visited`` have been."""
        done = set(visited)
        return all(b in done for b in self.prerequisites(ball))

    @property
    def edges(self) -> tuple[tuple[str, str], ...]:
        """``(before, after)`` pairs: ``before`` must be visited before ``after`` counts."""
        return tuple((b, a) for a, before in self.requires for b in before)

    def order(self) -> tuple[str, ...]:
        """One order visiting every ball in which each visit counts (topological)."""
        done: list[str] = []
        while len(done) < len(COLOURS):
            done.append(next(b for b in COLOURS if b not in done and self.unlocked(b, done)))
        return tuple(done)

    def _cycle(self) -> list[str]:
        """A cycle as ``[a, b, ..., a]`` (a requires b requires ... a), or ``[]``."""
        graph = dict(self.requires)
        state: dict[str, int] = {}  # 1 on the path, 2 finished
        path: list[str] = []

        def visit(ball: str) -> list[str]:
            state[ball] = 1
            path.append(ball)
            for nxt in graph.get(ball, ()):
                if state.get(nxt) == 1:
                    return [*path[path.index(nxt):], nxt]
                if nxt not in state and (found := visit(nxt)):
                    return found
            path.pop()
            state[ball] = 2
            return []

        for ball in COLOURS:
            if ball not in state and (found := visit(ball)):
                return found
        return []

    def __str__(self) -> str:
        if not self.requires:
            return "no precedences"
        return "; ".join(f"{ball} needs {', '.join(before)}" for ball, before in self.requires)


Point = tuple[float, float]


@dataclass(frozen=True)
class BallLayout:
    """The five balls' centres in the arm's plane (metres, shoulder at the origin).

    ``positions`` lists ``(colour, (x, y))``, normalised to colour order. Every ball must
    be present once, lie in the annulus ``BALL_INNER``..``BALL_OUTER`` and keep
    ``MIN_SEPARATION`` from the others; an offending value is named in the error.
    """

    positions: tuple[tuple[str, Point], ...]

    def __post_init__(self) -> None:
        seen: dict[str, Point] = {}
        for entry in self.positions:
            if not isinstance(entry, tuple | list) or len(entry) != 2:
                raise InputError(f"ball position {entry!r} must be a (colour, (x, y)) pair")
            colour, xy = entry
            check_colour(colour, "in the layout")
            if colour in seen:
                raise InputError(f"the layout places the {colour} ball twice")
            try:
                x, y = (float(v) for v in xy)
            except (TypeError, ValueError):
                raise InputError(f"the {colour} ball's position must be two numbers (x, y), "
                                 f"got {xy!r}") from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise InputError(f"the {colour} ball's position must be finite, got {xy!r}")
            r = math.hypot(x, y)
            if not BALL_INNER - 1e-9 <= r <= BALL_OUTER + 1e-9:
                raise InputError(f"the {colour} ball at ({x:.3f}, {y:.3f}) is {r:.3f} m from "
                                 f"the shoulder; balls lie {BALL_INNER} to {BALL_OUTER} m from it")
            seen[colour] = (x, y)
        missing = [c for c in COLOURS if c not in seen]
        if missing:
            raise InputError(f"the layout has no position for {', '.join(missing)}; it needs "
                             f"all of {', '.join(COLOURS)}")
        for i, a in enumerate(COLOURS):
            for b in COLOURS[i + 1:]:
                d = math.dist(seen[a], seen[b])
                if d < MIN_SEPARATION - 1e-9:
                    raise InputError(f"the {a} and {b} balls are {d:.3f} m apart; balls keep "
                                     f"at least {MIN_SEPARATION} m between centres")
        object.__setattr__(self, "positions", tuple((c, seen[c]) for c in COLOURS))

    @classmethod
    def random(cls, seed: int | None = None, max_tries: int = 10_000) -> BallLayout:
        """Seeded positions, uniform over the annulus' area, redrawn until separated."""
        rng = random.Random(f"reacher-layout:{seed}")
        placed: list[Point] = []
        for _ in range(max_tries):
            point = random_annulus_point(rng)
            if all(math.dist(point, q) >= MIN_SEPARATION for q in placed):
                placed.append(point)
                if len(placed) == len(COLOURS):
                    return cls(tuple(zip(COLOURS, placed, strict=True)))
        raise EngineError(f"no separated ball layout found in {max_tries} draws")

    def position(self, colour: str) -> Point:
        check_colour(colour)
        return dict(self.positions)[colour]

    def ball_at(self, point: Point, radius: float = VISIT_RADIUS) -> str | None:
        """The ball whose centre lies within ``radius`` of ``point`` (at most one: the
        separation is more than twice the visit radius)."""
        for colour, centre in self.positions:
            if math.dist(point, centre) <= radius:
                return colour
        return None


def random_annulus_point(rng: random.Random, inner: float = BALL_INNER,
                         outer: float = BALL_OUTER) -> Point:
    """A point uniform over the annulus' area (radius drawn by its square)."""
    r = math.sqrt(rng.uniform(inner**2, outer**2))
    angle = rng.uniform(-math.pi, math.pi)
    return (r * math.cos(angle), r * math.sin(angle))
