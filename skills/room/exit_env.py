"""Training episodes for the learned Room controllers: leave one random room eastwards.

Each episode builds a small real layout (3 x 3 rooms; the middle one, r5, is the room to
leave) and runs the real ``RoomEnv`` on it, so training sees exactly the dynamics the
controllers meet: doors, locks opened by held keys, keys picked up by walking over them.
What is random is what a room can hold in the layouts: its size, each side a wall, a
door, a lock that is closed, a lock whose key is held, or a lock opened before; zero to
two keys lying at cells where layouts put keys (not the centre, not a doorstep); the
agent on any other cell. The target direction is drawn too, and the observation is the
turned, agent-centred local view (``skills.room.local_view``), so training also covers
the frames' turns, which are not symmetric for even room sizes.

Success is entering the target room after collecting every key lying in the room,
as the controller must (that is what makes the rule ``FromTo: RoomHasKey(X,C) ->
HasKey(C)`` true). The reward is sparse, success being the measure: 1 on the step that
succeeds, 0 otherwise; leaving through another door, or into the target with a key left
behind, ends the episode with 0. So Q(s, a) = gamma^(n-1) for a success in n steps: the
step counts the controller's costs need, recovered exactly (n = 1 + log Q / log gamma).
This is the -1-per-step reward up to an affine map (-(1 - gamma^n)/(1 - gamma) =
(gamma Q - 1)/(1 - gamma), with failure worth never arriving), without its large
values: with -1 per step (and gamma 0.99) DQN settled on nearly equal Q-values of about
-90 for every action, too flat to act on. Episodes are truncated (not terminated) at
``step_limit``, so the rooms whose target side is blocked teach Q = 0, "never".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from ltl2pddl.errors import InputError
from skills.room.controllers import Direction
from skills.room.env import RoomEnv
from skills.room.layout import COLORS, Cell, RoomLayout
from skills.room.local_view import (
    ENV_ACTION,
    MAX_ROOM_SIZE,
    MIN_ROOM_SIZE,
    OBSERVATION_SIZE,
    check_room_size,
    local_observation,
    step_limit,
)
from skills.room.snapshot import RoomSnapshot

SIDES = ("wall", "door", "closed", "openable", "opened")
"""What one side of a room can be: ``closed`` is a lock whose key is not held,
``openable`` one whose key is held, ``opened`` one opened before."""

PASSABLE = ("door", "openable", "opened")
BLOCKED = ("wall", "closed")

ROOM = "r5"
"""The room every episode leaves: the middle of a 3 x 3 layout, so all four sides have
a neighbour."""

_NEIGHBOUR = {Direction.UP: "r2", Direction.DOWN: "r8", Direction.LEFT: "r4",
              Direction.RIGHT: "r6"}
_KEY_ROOMS = ("r1", "r3", "r7", "r9")
"""Where the keys of r5's locks lie (one corner room each), never in r5 itself."""
_OUTER_PAIRS = (("r1", "r2"), ("r2", "r3"))
"""Locks for the colours of the keys lying in r5: every key needs a lock somewhere."""


@dataclass(frozen=True)
class ExitTask:
    """One episode's room: its layout, the agent's state and the direction to leave."""

    layout: RoomLayout
    state: RoomSnapshot
    direction: Direction

    @property
    def target(self) -> str:
        return _NEIGHBOUR[self.direction]


def _key_offsets(size: int) -> list[Cell]:
    """Offsets where layouts let a key lie: neither the centre nor a doorstep."""
    centre, probe = size // 2, RoomLayout(rows=1, cols=1, room_size=size)
    return [(r, c) for r in range(size) for c in range(size)
            if (r, c) != (centre, centre) and (r, c) not in probe.doorstep_offsets()]


def random_task(rng: np.random.Generator, room_sizes: tuple[int, ...], blocked: float
                ) -> ExitTask:
    """A random room to leave; with probability ``blocked`` its target side is a wall or a
    closed lock."""
    size = int(rng.choice(room_sizes))
    direction = list(Direction)[int(rng.integers(4))]
    sides: dict[Direction, str] = {d: SIDES[int(rng.integers(len(SIDES)))] for d in Direction}
    choices = BLOCKED if rng.random() < blocked else PASSABLE
    sides[direction] = choices[int(rng.integers(len(choices)))]
    walls = [(ROOM, _NEIGHBOUR[d]) for d, kind in sides.items() if kind == "wall"]
    locks: list[tuple[str, str, str]] = []
    keys: list[tuple[str, str, Cell]] = []
    held: set[str] = set()
    opened = set()
    locked = [d for d in Direction if sides[d] in ("closed", "openable", "opened")]
    for k, d in enumerate(locked):
        color = COLORS[k]
        locks.append((ROOM, _NEIGHBOUR[d], color))
        keys.append((color, _KEY_ROOMS[k], (0, 0)))
        if sides[d] != "closed":
            held.add(color)
        if sides[d] == "opened":
            opened.add(frozenset((ROOM, _NEIGHBOUR[d])))
    offsets = _key_offsets(size)
    n_keys = int(rng.integers(3))
    for k, index in enumerate(rng.choice(len(offsets), size=n_keys, replace=False)):
        color = COLORS[len(locked) + k]
        locks.append((*_OUTER_PAIRS[k], color))
        keys.append((color, ROOM, offsets[int(index)]))
    layout = RoomLayout(rows=3, cols=3, room_size=size, walls=frozenset(
        frozenset(p) for p in walls), locks=tuple(locks), keys=tuple(keys), name="exit-task")
    lying = {layout.room_cell(ROOM, off) for _, room, off in keys if room == ROOM}
    cells = [c for c in layout.room_cells(ROOM) if c not in lying]
    pos = cells[int(rng.integers(len(cells)))]
    state = RoomSnapshot(pos, ROOM, frozenset(held), frozenset(opened), frozenset((ROOM,)))
    return ExitTask(layout, state, direction)


class RoomExitEnv(gymnasium.Env[np.ndarray, np.int64]):
    """Episodes of ``FromTo`` from a random room (see the module doc), in the turned view.

    ``info["is_success"]`` is set at the end of each episode, for progress bars.
    """

    metadata = {"render_modes": []}

    def __init__(self, room_sizes: tuple[int, ...] = tuple(range(MIN_ROOM_SIZE,
                                                                   MAX_ROOM_SIZE + 1)),
                 blocked: float = 0.1) -> None:
        if not room_sizes:
            raise InputError("room_sizes must name at least one room size")
        for size in room_sizes:
            check_room_size(size)
        if not 0.0 <= blocked <= 1.0:
            raise InputError(f"blocked must be a probability, got {blocked}")
        self.room_sizes = tuple(room_sizes)
        self.blocked = blocked
        self.observation_space = spaces.Box(0.0, 1.0, shape=(OBSERVATION_SIZE,),
                                            dtype=np.float32)
        self.action_space = spaces.Discrete(4)
        self._task: ExitTask | None = None
        self._env: RoomEnv | None = None
        self._steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._task = random_task(self.np_random, self.room_sizes, self.blocked)
        self._env = RoomEnv(self._task.layout)
        self._env.set_snapshot(self._task.state)
        self._steps = 0
        return self._observation(), {}

    def _observation(self) -> np.ndarray:
        assert self._task is not None and self._env is not None
        return local_observation(self._task.layout, self._env.get_snapshot(),
                                 self._task.direction)

    def step(self, action: np.int64 | int
             ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._task is None or self._env is None:
            raise InputError("call reset() before step()")
        task, env = self._task, self._env
        env.step(ENV_ACTION[task.direction][int(action)])
        self._steps += 1
        if env.room == ROOM:
            truncated = self._steps >= step_limit(task.layout.room_size)
            info = {"is_success": False} if truncated else {}
            return self._observation(), 0.0, False, truncated, info
        keys_left = any(room == ROOM for _, room, _ in env.keys_lying())
        success = env.room == task.target and not keys_left
        reward = 1.0 if success else 0.0
        # the agent is now outside the room: the view of the room it left, as it was
        state = env.get_snapshot()
        last = local_observation(task.layout, RoomSnapshot(
            task.layout.door_cell(ROOM, env.room), ROOM, state.held, state.opened,
            state.visited), task.direction)
        return last, reward, True, False, {"is_success": success}
