"""What a learned Room controller sees: the current room only, turned so its goal is east,
centred on the agent.

The paper's low-level policies get "the map of the current room only". Here that map is
the room's interior and its wall ring (with the four door cells), one-hot per cell in
``CHANNELS``, and flattened. There is no global map and no room id, so what the policy
learns about one room holds in every room of every layout.

The map is drawn around the agent (egocentric): the agent is always the middle cell of
a ``GRID`` x ``GRID`` window, large enough to hold the largest supported room from any
cell, and everything outside the room reads as wall. So the way to a door or a key is
where that door or key is in the window, which a small network reads off directly. A
map at fixed place in the window, with the agent as one more one-hot channel, was tried
first: a 32 x 32 MLP then has to combine the agent's and a key's one-hot positions into
a distance, which it did not learn (21-40% success with keys lying, against 88-96% for
this view after the same training).

Rooms are square and their doors sit in the middle of each wall, so the four
``FromTo`` directions are one task seen in four frames: the view is rotated so that
the target direction is always east, and the policy's action is rotated back. One
policy with the direction given by the frame replaces four (a quarter of the training
for each, and no direction input the network must learn to read). For even room sizes
the middle of a wall is one cell off centre, so a rotated view puts some doors one cell
off the middle: the network sees door cells, never assumes where they are, and is
trained on rotated views of every direction.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ltl2pddl.errors import InputError
from skills.room.controllers import Direction
from skills.room.env import DELTAS
from skills.room.layout import Cell, Pair, RoomLayout
from skills.room.snapshot import RoomSnapshot

MIN_ROOM_SIZE = 3
MAX_ROOM_SIZE = 7
"""Room sizes the view (and so the shipped policy) supports."""

CHANNELS: tuple[str, ...] = ("wall", "key", "door_open", "door_closed")
"""One-hot cell channels; a cell in none of them is floor. ``wall`` also marks everything
outside the room; ``door_open`` is a door that lets the agent through now (unlocked, a
lock opened before, or a lock whose key is held); ``door_closed`` a lock whose key is
not held."""

OBSERVATION_ID = "room-egocentric-v1"
"""Names this encoding in policy files, so weights trained on another view are refused."""

GRID = 2 * (MAX_ROOM_SIZE + 1) + 1
"""The window's side: from a door cell the far wall of the largest room is S_MAX + 1 away."""
OBSERVATION_SIZE = len(CHANNELS) * GRID * GRID

_WALL, _KEY, _OPEN, _CLOSED = range(len(CHANNELS))

TURNS: Mapping[Direction, int] = {
    Direction.RIGHT: 0, Direction.DOWN: 1, Direction.LEFT: 2, Direction.UP: 3,
}
"""Counter-clockwise quarter turns (``np.rot90``'s ``k``) that bring each direction east."""


def _turn(delta: Cell, quarters: int) -> Cell:
    """``delta`` after ``quarters`` counter-clockwise quarter turns, as ``np.rot90`` turns
    a grid: a vector (dr, dc) becomes (-dc, dr) per turn."""
    dr, dc = delta
    for _ in range(quarters % 4):
        dr, dc = -dc, dr
    return dr, dc


ENV_ACTION: Mapping[Direction, tuple[int, ...]] = {
    d: tuple(DELTAS.index(_turn(delta, -TURNS[d])) for delta in DELTAS) for d in Direction
}
"""For each direction, the env action of each action in the turned view."""


def step_limit(room_size: int) -> int:
    """Steps a controller (and a training episode) gets: 3 S^2, several times the longest
    shortest route (over two keys and out) in a room of size S."""
    return 3 * room_size * room_size


def check_room_size(room_size: int) -> None:
    if not MIN_ROOM_SIZE <= room_size <= MAX_ROOM_SIZE:
        raise InputError(
            f"learned Room controllers support room sizes {MIN_ROOM_SIZE}..{MAX_ROOM_SIZE}, "
            f"got {room_size}; use the bfs controller for other sizes"
        )


@dataclass(frozen=True)
class _RoomGeometry:
    """What of a room's view depends on the layout only, worked out once per room."""

    origin: Cell
    doors: tuple[tuple[Pair, str | None, Cell], ...]
    """Each door: its pair, its lock's colour (None if unlocked), its cell in the block."""
    keys: tuple[tuple[str, Cell], ...]
    """Each key of the layout lying in this room: colour, cell in the block."""


@lru_cache(maxsize=4096)
def _geometry(layout: RoomLayout, room: str) -> _RoomGeometry:
    r0, c0 = layout.room_origin(room)
    locks = layout.lock_map
    doors = []
    for other in layout.grid_neighbours(room):
        pair = frozenset((room, other))
        if pair not in layout.walls:
            r, c = layout.door_cell(room, other)
            doors.append((pair, locks.get(pair), (r - r0 + 1, c - c0 + 1)))
    keys = tuple((color, (dr + 1, dc + 1)) for color, key_room, (dr, dc) in layout.keys
                 if key_room == room)
    return _RoomGeometry((r0, c0), tuple(doors), keys)


def local_observation(layout: RoomLayout, state: RoomSnapshot, direction: Direction
                      ) -> np.ndarray:
    """The flattened, turned, agent-centred view of ``state.room`` for leaving it towards
    ``direction``.

    The agent may stand in the room or on one of its door cells; the keys shown are the
    layout's keys lying in the room (not held).
    """
    size = layout.room_size
    check_room_size(size)
    geometry = _geometry(layout, state.room)
    block = np.zeros((len(CHANNELS) + 1, size + 2, size + 2), dtype=np.float32)
    block[_WALL] = 1.0
    block[_WALL, 1:-1, 1:-1] = 0.0
    for pair, color, (r, c) in geometry.doors:
        passable = color is None or pair in state.opened or color in state.held
        block[_WALL, r, c] = 0.0
        block[_OPEN if passable else _CLOSED, r, c] = 1.0
    for color, (r, c) in geometry.keys:
        if color not in state.held:
            block[_KEY, r, c] = 1.0
    r0, c0 = geometry.origin
    ar, ac = state.pos[0] - r0 + 1, state.pos[1] - c0 + 1
    if not (0 <= ar < size + 2 and 0 <= ac < size + 2) or block[_WALL, ar, ac]:
        raise InputError(f"the agent at {state.pos} is not inside {state.room} or on one of "
                         "its doors")
    block[-1, ar, ac] = 1.0  # where the agent is, to find it after the turn
    turned = np.rot90(block, k=TURNS[direction], axes=(1, 2))
    tr, tc = np.unravel_index(int(np.argmax(turned[-1])), turned.shape[1:])
    view = np.zeros((len(CHANNELS), GRID, GRID), dtype=np.float32)
    view[_WALL] = 1.0
    top, left = GRID // 2 - int(tr), GRID // 2 - int(tc)
    view[:, top:top + size + 2, left:left + size + 2] = turned[:-1]
    return view.reshape(-1)
