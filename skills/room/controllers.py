"""Skills: one hand-written controller per direction, executing ``FromTo(X, Y)``.

These shortest-path controllers are the ``bfs`` reference: the learned controller
(``skills.room.learned``) is called the same way, refuses the same requests, and is
measured against their step counts (``skills.room.evaluation``).

A controller drives the low-level env with ordinary ``step`` calls, so its cost is
honest (cells walked) and the env's own rules decide what happens at doors. Before
leaving room X it walks over every key lying in X: that is what makes the paper's
rule ``FromTo(X,Y): RoomHasKey(X,C) -> HasKey(C), not RoomHasKey(X,C)`` true, and
it is a rule the learner must discover, since nothing in the symbols announces it.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum

from ltl2pddl.errors import UnknownName
from skills.room.env import DELTAS, DOWN, LEFT, RIGHT, UP, RoomEnv
from skills.room.layout import Cell, RoomLayout


class Direction(Enum):
    """A controller's heading; the value is the env action that moves that way."""

    UP = UP
    DOWN = DOWN
    LEFT = LEFT
    RIGHT = RIGHT

    @property
    def delta(self) -> Cell:
        return DELTAS[self.value]


def direction_between(layout: RoomLayout, source: str, target: str) -> Direction | None:
    """The direction from ``source`` to ``target``; None unless they are grid neighbours."""
    (i, j), (k, m) = layout.room_position(source), layout.room_position(target)
    return {
        (-1, 0): Direction.UP,
        (1, 0): Direction.DOWN,
        (0, -1): Direction.LEFT,
        (0, 1): Direction.RIGHT,
    }.get((k - i, m - j))


@dataclass(frozen=True)
class SkillResult:
    """What one controller run did; on failure the env has already been restored.

    ``steps`` counts the low-level moves attempted (also on failure: the effort the
    attempt cost before it was undone); ``cells`` is the walk, starting position
    first, and is only the full route on success.
    """

    success: bool
    steps: int
    cells: tuple[Cell, ...]
    reason: str = ""


def _bfs_path(start: Cell, goal: Cell, allowed: frozenset[Cell]) -> list[Cell] | None:
    """A shortest 4-connected path from ``start`` to ``goal`` through ``allowed`` cells.

    BFS distances from the goal pick the shortest paths; among those the walk keeps
    closest to the straight segment, so routes look like staircases rather than
    hugging walls (which matters only for pictures, never for cost).
    """
    dist: dict[Cell, int] = {goal: 0}
    frontier = deque([goal])
    while frontier and start not in dist:
        cell = frontier.popleft()
        for dr, dc in DELTAS:
            nxt = (cell[0] + dr, cell[1] + dc)
            if nxt not in dist and (nxt in allowed or nxt == start):
                dist[nxt] = dist[cell] + 1
                frontier.append(nxt)
    if start not in dist:
        return None
    (r0, c0), (r1, c1) = start, goal
    length = math.hypot(r1 - r0, c1 - c0) or 1.0

    def off_line(cell: Cell) -> float:
        return abs((r1 - r0) * (cell[1] - c0) - (c1 - c0) * (cell[0] - r0)) / length

    path = [start]
    while path[-1] != goal:
        r, c = path[-1]
        steps = [(r + dr, c + dc) for dr, dc in DELTAS]
        nxt = min((n for n in steps if dist.get(n) == dist[(r, c)] - 1), key=off_line)
        path.append(nxt)
    return path


def _action_towards(a: Cell, b: Cell) -> int:
    return DELTAS.index((b[0] - a[0], b[1] - a[1]))


class DirectionController:
    """Leaves the current room through its door in one direction."""

    def __init__(self, direction: Direction) -> None:
        self.direction = direction

    def __repr__(self) -> str:
        return f"DirectionController({self.direction.name})"

    def plan(self, env: RoomEnv, source: str) -> list[Cell] | None:
        """The cells to walk inside ``source``: over its lying keys, to the door's front.

        The key order is the shortest tour (rooms hold at most a few keys, so trying
        every order is cheap); None if some cell cannot be reached.
        """
        lay = env.layout
        dr, dc = self.direction.delta
        door = self._door(lay, source)
        front = (door[0] - dr, door[1] - dc)
        allowed = frozenset(lay.room_cells(source)) | {env.pos}
        keys = [cell for _, room, cell in env.keys_lying() if room == source]
        orders: Iterable[tuple[Cell, ...]] = (
            itertools.permutations(keys) if len(keys) <= 6 else [tuple(keys)]
        )
        best: list[Cell] | None = None
        for order in orders:
            path = [env.pos]
            for goal in (*order, front):
                leg = _bfs_path(path[-1], goal, allowed)
                if leg is None:
                    break
                path.extend(leg[1:])
            else:
                if best is None or len(path) < len(best):
                    best = path
        return best

    def _door(self, layout: RoomLayout, source: str) -> Cell:
        i, j = layout.room_position(source)
        dr, dc = self.direction.delta
        return layout.door_cell(source, layout.room_at(i + dr, j + dc))

    def __call__(self, env: RoomEnv, source: str, target: str) -> SkillResult:
        """Execute ``FromTo(source, target)``; restore the env snapshot if it fails."""
        lay = env.layout
        start = env.pos
        if direction_between(lay, source, target) is not self.direction:
            return SkillResult(
                False, 0, (start,), f"{target} is not {self.direction.name} of {source}"
            )
        if env.room != source:
            return SkillResult(False, 0, (start,), f"the agent is in {env.room}, not {source}")
        if frozenset((source, target)) in lay.walls:
            return SkillResult(False, 0, (start,), f"a wall separates {source} and {target}")
        path = self.plan(env, source)
        if path is None:
            return SkillResult(False, 0, (start,), f"no path inside {source} to its door")
        snapshot = env.get_snapshot()
        cells = [start]
        steps = 0
        moves = [_action_towards(a, b) for a, b in itertools.pairwise(path)]
        moves += [self.direction.value, self.direction.value]  # onto the door, into target
        for action in moves:
            before = env.pos
            env.step(action)
            steps += 1
            if env.pos == before:
                env.set_snapshot(snapshot)
                color = lay.lock_map.get(frozenset((source, target)))
                reason = (
                    f"the door {source}-{target} is locked ({color}) and the key is not held"
                    if color is not None
                    else f"blocked at {before}"
                )
                return SkillResult(False, steps, (start,), reason)
            cells.append(env.pos)
        if env.room != target:  # cannot happen with a consistent layout; never lie about it
            env.set_snapshot(snapshot)
            return SkillResult(False, steps, (start,), f"ended in {env.room}, not {target}")
        return SkillResult(True, steps, tuple(cells))


CONTROLLERS: dict[Direction, DirectionController] = {d: DirectionController(d) for d in Direction}


def run_from_to(env: RoomEnv, source: str, target: str) -> SkillResult:
    """Dispatch ``FromTo(source, target)`` to the controller of its direction.

    Non-neighbouring rooms have no controller: the attempt fails without moving.
    """
    lay = env.layout
    for room in (source, target):
        if room not in lay.room_names:
            raise UnknownName(f"unknown room {room!r} in layout {lay.name!r}")
    direction = direction_between(lay, source, target)
    if direction is None:
        return SkillResult(False, 0, (env.pos,), f"{source} and {target} are not grid neighbours")
    return CONTROLLERS[direction](env, source, target)
