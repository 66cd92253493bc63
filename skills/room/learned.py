"""The learned Room controller: ``FromTo(X, Y)`` by a DQN policy that sees room X only.

It is called like the shortest-path controllers (``run_from_to``), refuses the same
impossible requests before moving, and drives the env with ordinary ``step`` calls, so
the env's own rules decide what happens at doors and the step count is honest. The
policy acts greedily on the turned local view (``skills.room.local_view``) until the
agent enters Y or the step limit is spent. The attempt fails, and the env is restored
to the snapshot taken before it, if the agent runs out of steps (a closed lock, or a
policy that dithers), walks into another room, or enters Y with a key of X still lying
there: the skill's contract is to collect X's keys on the way out, as the shortest-path
controller does, which is what makes the learned rule
``FromTo: RoomHasKey(X,C) -> HasKey(C)`` true.

The Q-values also price ``FromTo`` for planners: trained with reward 1 on success and
discount g, a route of n steps is worth V = g^(n-1), so n = 1 + log V / log g
(``expected_steps``).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ltl2pddl.errors import InputError, UnknownName
from skills.room.controllers import Direction, SkillResult, direction_between
from skills.room.env import RoomEnv
from skills.room.layout import Cell, RoomLayout
from skills.room.local_view import ENV_ACTION, check_room_size, local_observation, step_limit
from skills.room.snapshot import RoomSnapshot

if TYPE_CHECKING:
    from stable_baselines3 import DQN


def steps_from_value(values: np.ndarray, gamma: float, limit: float) -> np.ndarray:
    """Step counts n with gamma^(n-1) = value (the training reward is 1 on success, see
    ``skills.room.exit_env``), clipped to [1, limit]; a value of 0 or below (never
    arriving) gives ``limit``."""
    values = np.asarray(values, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        steps = 1.0 + np.log(np.where(values > 0, values, 1e-300)) / math.log(gamma)
    return np.clip(np.where(values > 0, steps, limit), 1.0, limit)


def arrival_cell(layout: RoomLayout, source: str, target: str) -> Cell:
    """Where ``FromTo(source, target)`` ends: the doorstep of ``target`` behind the door,
    which is where the next ``FromTo`` of a plan starts."""
    (dr, dc) = _direction(layout, source, target).delta
    r, c = layout.door_cell(source, target)
    return (r + dr, c + dc)


def _direction(layout: RoomLayout, source: str, target: str) -> Direction:
    direction = direction_between(layout, source, target)
    if direction is None:
        raise InputError(f"{source} and {target} are not grid neighbours")
    return direction


def _numpy_layers(model: DQN) -> list[tuple[np.ndarray, np.ndarray]]:
    """The online Q-network's linear layers as (weight.T, bias) arrays; the network is the
    ``MlpPolicy`` the policy file describes (flatten, then Linear and ReLU, ..., Linear)."""
    import torch

    layers = [m for m in model.q_net.q_net if isinstance(m, torch.nn.Linear)]
    others = [m for m in model.q_net.q_net
              if not isinstance(m, torch.nn.Linear | torch.nn.ReLU)]
    if not layers or others:
        raise InputError(f"the Room policy must be Linear layers with ReLU between them, got "
                         f"{model.q_net.q_net}")
    return [(m.weight.detach().cpu().numpy().T.copy(), m.bias.detach().cpu().numpy().copy())
            for m in layers]


_Start = tuple[type, Cell, str, frozenset[str], frozenset[frozenset[str]], str]
"""What an attempt's outcome depends on besides the layout: the env's class, the cell,
the room, keys held, locks opened, and the target room."""

_Outcome = tuple[SkillResult, tuple[Cell, str, frozenset[str], frozenset[frozenset[str]],
                                    frozenset[str]] | None]
"""The result and the end state (cell, room, keys, locks, rooms newly visited), or None
where the env ended where it began (a failure is undone)."""

_OUTCOMES_REMEMBERED = 200_000
_LAYOUTS_REMEMBERED = 64


class LearnedRoomController:
    """``FromTo(X, Y)`` for every direction, by one DQN policy (see the module doc)."""

    name = "learned"

    def __init__(self, model: DQN) -> None:
        self.model = model
        self.gamma = float(model.gamma)
        self._layers = _numpy_layers(model)
        self._outcomes: dict[int, tuple[RoomLayout, dict[_Start, _Outcome]]] = {}

    def __repr__(self) -> str:
        return f"LearnedRoomController(gamma={self.gamma})"

    @classmethod
    def load(cls, path: Path | str | None = None) -> LearnedRoomController:
        """The shipped policy, or the one described at ``path``, loaded without unpickling."""
        from skills.room.policy_file import load_room_policy

        return cls(load_room_policy(path))

    # ---- acting ----------------------------------------------------------------------

    def q_values(self, observations: np.ndarray) -> np.ndarray:
        """Q(s, a) for a batch of local views, shape (n, 4), by a NumPy copy of the
        network: one torch call per step costs about a millisecond (more when another
        process holds the cores), the copy a few microseconds, and an episode is one call
        per cell walked."""
        x = np.asarray(observations, dtype=np.float32).reshape(len(observations), -1)
        for i, (weight, bias) in enumerate(self._layers):
            x = x @ weight + bias
            if i < len(self._layers) - 1:
                x = np.maximum(x, 0.0)
        return x

    def _refusal(self, env: RoomEnv, source: str, target: str) -> str | None:
        """Why the attempt cannot start (the shortest-path controllers' refusals), or None."""
        lay = env.layout
        for room in (source, target):
            if room not in lay.room_names:
                raise UnknownName(f"unknown room {room!r} in layout {lay.name!r}")
        if direction_between(lay, source, target) is None:
            return f"{source} and {target} are not grid neighbours"
        if env.room != source:
            return f"the agent is in {env.room}, not {source}"
        if frozenset((source, target)) in lay.walls:
            return f"a wall separates {source} and {target}"
        return None

    def __call__(self, env: RoomEnv, source: str, target: str) -> SkillResult:
        """Execute ``FromTo(source, target)``; restore the env snapshot if it fails.

        The greedy policy and the env's moves are deterministic, so an attempt's outcome
        is a function of the layout and of where it starts (cell, keys held, locks open;
        the rooms visited before change nothing but themselves): outcomes are remembered
        and replayed, which makes the thousands of operators an RL baseline trains on
        cost microseconds instead of a network call per cell. ``walk`` always walks."""
        start = env.pos
        refusal = self._refusal(env, source, target)
        if refusal is not None:
            return SkillResult(False, 0, (start,), refusal)
        before = env.get_snapshot()
        key = (type(env), before.pos, before.room, before.held, before.opened, target)
        lay = env.layout
        entry = self._outcomes.get(id(lay))
        if entry is None or entry[0] is not lay:
            if len(self._outcomes) >= _LAYOUTS_REMEMBERED:
                self._outcomes.clear()
            entry = self._outcomes[id(lay)] = (lay, {})  # holding lay keeps its id unique
        outcomes = entry[1]
        known = outcomes.get(key)
        if known is None:
            result = self.walk(env, source, target)
            after = env.get_snapshot()
            entered = frozenset(room for cell in result.cells[1:]
                                if (room := lay.room_of_cell(cell)) is not None)
            known = (result, None if after == before else
                     (after.pos, after.room, after.held, after.opened, entered))
            if len(outcomes) >= _OUTCOMES_REMEMBERED:
                outcomes.clear()
            outcomes[key] = known
            return result
        result, end = known
        if end is not None:
            pos, room, held, opened, entered = end
            env.set_snapshot(RoomSnapshot(pos, room, held, opened, before.visited | entered))
        return result

    def walk(self, env: RoomEnv, source: str, target: str) -> SkillResult:
        """Run the policy cell by cell (``__call__`` without its memory of outcomes)."""
        start = env.pos
        refusal = self._refusal(env, source, target)
        if refusal is not None:
            return SkillResult(False, 0, (start,), refusal)
        lay = env.layout
        check_room_size(lay.room_size)
        direction = _direction(lay, source, target)
        actions = ENV_ACTION[direction]
        snapshot = env.get_snapshot()
        cells = [start]
        limit = step_limit(lay.room_size)
        for steps in range(1, limit + 1):
            view = local_observation(lay, env.get_snapshot(), direction)
            env.step(actions[int(np.argmax(self.q_values(view[None])[0]))])
            if env.pos != cells[-1]:
                cells.append(env.pos)
            if env.room != source:
                return self._arrived(env, snapshot, source, target, steps, tuple(cells))
        env.set_snapshot(snapshot)
        return SkillResult(False, limit, (start,), self._stuck_reason(lay, snapshot, target,
                                                                       limit))

    @staticmethod
    def _arrived(env: RoomEnv, snapshot: RoomSnapshot, source: str, target: str, steps: int,
                 cells: tuple[Cell, ...]) -> SkillResult:
        """The result once the agent has left ``source``: success only into ``target`` with
        every key of ``source`` collected; otherwise undone."""
        left = sorted(c for c, room, _ in env.keys_lying() if room == source)
        if env.room == target and not left:
            return SkillResult(True, steps, cells)
        reason = (f"entered {target} with the {', '.join(left)} key(s) still in {source}"
                  if env.room == target else f"walked into {env.room}, not {target}")
        env.set_snapshot(snapshot)
        return SkillResult(False, steps, (snapshot.pos,), reason)

    @staticmethod
    def _stuck_reason(lay: RoomLayout, snapshot: RoomSnapshot, target: str, limit: int) -> str:
        pair = frozenset((snapshot.room, target))
        color = lay.lock_map.get(pair)
        if color is not None and pair not in snapshot.opened and color not in snapshot.held:
            return (f"the door {snapshot.room}-{target} is locked ({color}) and the key is not "
                    f"held: not through within {limit} steps")
        return f"did not reach {target} within {limit} steps"

    # ---- costs -----------------------------------------------------------------------

    def expected_steps(self, layout: RoomLayout,
                       queries: Sequence[tuple[RoomSnapshot, str]]) -> np.ndarray:
        """The policy's expected steps of ``FromTo(state.room, target)`` from each state
        (position, held keys and opened locks), in one batched network call.

        From max Q, by the inversion in the module doc, clipped to [1, step limit]. A
        direction the policy was trained to see as hopeless (a wall, a closed lock) has a
        Q-value near 0 and so a cost far above any passable one (from the centre of the
        default layout's r6: about 50 steps through the closed red lock, 4 through its open
        doors), at most the step limit. Non-neighbours are refused.
        """
        check_room_size(layout.room_size)
        if not queries:
            return np.zeros(0)
        views = np.stack([local_observation(layout, state, _direction(layout, state.room, t))
                          for state, t in queries])
        values = self.q_values(views).max(axis=1)
        return steps_from_value(values, self.gamma, step_limit(layout.room_size))


_SHARED: dict[tuple[str, int, int], LearnedRoomController] = {}
_SHARED_LOCK = threading.Lock()


def shared_controller(path: Path | str | None = None) -> LearnedRoomController:
    """The controller described at ``path`` (None: the shipped one), loaded once per process
    and file version: every ``RoomWorld`` of a collection or a benchmark uses the same
    weights, so loading them per world would only repeat the work. A file changed since
    (another size or mtime) is loaded again."""
    from skills.room.policy_file import DEFAULT_POLICY

    source = Path(DEFAULT_POLICY if path is None else path)
    if source.suffix == ".pt":
        source = source.with_suffix(".json")
    try:
        stat = source.stat()
        key = (str(source.resolve()), stat.st_mtime_ns, stat.st_size)
    except OSError:
        return LearnedRoomController.load(source)  # the loader says what is wrong
    with _SHARED_LOCK:
        if key not in _SHARED:
            _SHARED[key] = LearnedRoomController.load(source)
        return _SHARED[key]
