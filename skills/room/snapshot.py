"""The Room's low-level state as plain data, and what shows one (an env or a world).

These live apart from ``RoomEnv`` so that the renderer can draw a state without
importing the env or the world that produce it: imports run layout -> snapshot ->
env -> controllers -> world, and the renderer needs only layout and snapshot (the
env and the world call the renderer, never the other way round).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from skills.room.layout import Cell, Pair, RoomLayout


@dataclass(frozen=True)
class RoomSnapshot:
    """The whole low-level state: enough to restore the env and to draw it.

    ``room`` is stored (not derived from ``pos``) because on a door cell the agent
    still counts as being in the room it came from. Keys lying in rooms are the
    layout's keys minus ``held``: keys are never consumed.
    """

    pos: Cell
    room: str
    held: frozenset[str]
    opened: frozenset[Pair]
    visited: frozenset[str]


@runtime_checkable
class RoomView(Protocol):
    """Something whose current Room state can be drawn: a ``RoomEnv`` or a ``RoomWorld``."""

    @property
    def layout(self) -> RoomLayout: ...

    def get_snapshot(self) -> RoomSnapshot: ...


@runtime_checkable
class RoutedRoomView(RoomView, Protocol):
    """A ``RoomView`` that also remembers the cells walked so far (``RoomWorld``), which a
    picture draws by default."""

    @property
    def route(self) -> Sequence[Cell]: ...
