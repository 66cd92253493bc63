"""The low-level Room grid as a gymnasium environment.

The agent moves one cell per step. Everything the symbolic layer sees (``labels()``)
is computed from the low-level state, never stored beside it, so the two cannot
drift apart; snapshots capture that state whole so that a failed skill can be
undone exactly (the paper's convention for failed operators).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from ltl2pddl.core.symbols import Atom, State
from ltl2pddl.errors import InputError
from skills.room.layout import Cell, Pair, RoomLayout
from skills.room.render import render_ascii, render_image
from skills.room.snapshot import RoomSnapshot

UP, DOWN, LEFT, RIGHT = 0, 1, 2, 3
ACTION_NAMES: tuple[str, ...] = ("up", "down", "left", "right")
DELTAS: tuple[Cell, ...] = ((-1, 0), (1, 0), (0, -1), (0, 1))


class RoomEnv(gymnasium.Env[np.ndarray, np.int64]):
    """Rooms joined by doors, some walled, some locked; keys open locks for good.

    Observation: ``[row, col, key bits..., lock bits...]`` with one bit per key of the
    layout (held) and one per lock (opened), in layout order. Rewards are always 0:
    tasks are given as LTL instructions above this level, not as rewards.
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 8}

    def __init__(self, layout: RoomLayout | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(
                f"render_mode {render_mode!r} not supported; use one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.layout = layout if layout is not None else RoomLayout.default()
        self.render_mode = render_mode
        lay = self.layout
        self._key_colors = tuple(c for c, _, _ in lay.keys)
        self._key_cells: dict[Cell, str] = {lay.key_cell(c): c for c in self._key_colors}
        self._lock_pairs: tuple[Pair, ...] = tuple(frozenset((a, b)) for a, b, _ in lay.locks)
        self._lock_colors = lay.lock_map
        self._doors = lay.door_cells()
        self._pair_atoms = self._door_pairs()
        self.action_space = spaces.Discrete(4)
        nvec = [lay.height, lay.width] + [2] * (len(self._key_colors) + len(self._lock_pairs))
        self.observation_space = spaces.MultiDiscrete(np.array(nvec, dtype=np.int64))
        start = lay.start or lay.room_names[0]
        self._state = RoomSnapshot(
            lay.centre_cell(start), start, frozenset(), frozenset(), frozenset((start,))
        )

    def _door_pairs(self) -> tuple[tuple[str, str, Pair], ...]:
        return tuple((*self.layout.ordered(p), p) for p in self.layout.doors)

    # ------------------------------------------------------------------ gym API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start in the centre of the layout's start room, else a seeded random room.

        ``options={"start": "r5"}`` overrides the start room for one episode (tests,
        demonstrations) without building a new layout.
        """
        super().reset(seed=seed)
        lay = self.layout
        start = (options or {}).get("start") or lay.start
        if start is None:
            start = lay.room_names[int(self.np_random.integers(lay.n_rooms))]
        elif start not in lay.room_names:
            raise InputError(f"start room {start!r} is not a room of layout {lay.name!r}")
        self._state = RoomSnapshot(
            lay.centre_cell(start), start, frozenset(), frozenset(), frozenset((start,))
        )
        return self._obs(), self._info()

    def step(
        self, action: np.int64 | int
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        a = int(action)
        if not 0 <= a < 4:
            raise InputError(f"action must be 0..3 (up, down, left, right), got {action!r}")
        self._state = self._transition(self._state, a)
        return self._obs(), 0.0, False, False, self._info()

    def render(self) -> Any:
        if self.render_mode == "ansi":
            return render_ascii(self.layout, self)
        if self.render_mode == "rgb_array":
            return np.asarray(render_image(self).convert("RGB"))
        return None

    # ------------------------------------------------------------------ dynamics

    def _transition(self, s: RoomSnapshot, action: int) -> RoomSnapshot:
        """One cell move; blocked moves leave the state exactly as it was."""
        dr, dc = DELTAS[action]
        target = (s.pos[0] + dr, s.pos[1] + dc)
        room = self.layout.room_of_cell(target)
        if room is not None:
            held = s.held
            color = self._key_cells.get(target)
            if color is not None:
                held = held | {color}
            return RoomSnapshot(target, room, held, s.opened, s.visited | {room})
        pair = self._doors.get(target)
        if pair is None:
            return s  # wall (or outside the map)
        color = self._lock_colors.get(pair)
        opened = s.opened
        if color is not None and pair not in opened:
            if color not in s.held:
                return s
            opened = opened | {pair}
        return RoomSnapshot(target, s.room, s.held, opened, s.visited)

    def _obs(self) -> np.ndarray:
        s = self._state
        bits = [int(c in s.held) for c in self._key_colors]
        bits += [int(p in s.opened) for p in self._lock_pairs]
        return np.array([s.pos[0], s.pos[1], *bits], dtype=np.int64)

    def _info(self) -> dict[str, Any]:
        return {"room": self._state.room}

    # ------------------------------------------------------------------ symbolic view

    @property
    def pos(self) -> Cell:
        return self._state.pos

    @property
    def room(self) -> str:
        return self._state.room

    @property
    def held(self) -> frozenset[str]:
        return self._state.held

    def keys_lying(self) -> tuple[tuple[str, str, Cell], ...]:
        """(colour, room, cell) of every key not yet collected."""
        lay = self.layout
        return tuple(
            (c, room, lay.room_cell(room, off))
            for c, room, off in lay.keys
            if c not in self._state.held
        )

    def labels(self) -> State:
        """L(s): the atoms of ``room_signature()`` true in the current state."""
        s = self._state
        atoms: set[Atom] = {Atom("At", (s.room,))}
        atoms |= {Atom("Visited", (r,)) for r in s.visited}
        for a, b, pair in self._pair_atoms:
            color = self._lock_colors.get(pair)
            if color is None or pair in s.opened:
                atoms |= {Atom("Connect", (a, b)), Atom("Connect", (b, a))}
            else:
                atoms |= {Atom("Lock", (a, b, color)), Atom("Lock", (b, a, color))}
        atoms |= {Atom("HasKey", (c,)) for c in s.held}
        atoms |= {
            Atom("RoomHasKey", (room, c)) for c, room, _ in self.layout.keys if c not in s.held
        }
        return frozenset(atoms)

    def get_snapshot(self) -> RoomSnapshot:
        return self._state

    def set_snapshot(self, snap: RoomSnapshot) -> None:
        lay = self.layout
        if snap.room not in lay.room_names:
            raise InputError(f"snapshot room {snap.room!r} is not in layout {lay.name!r}")
        if lay.room_of_cell(snap.pos) is None and snap.pos not in self._doors:
            raise InputError(f"snapshot position {snap.pos} is not a free cell of {lay.name!r}")
        self._state = snap
