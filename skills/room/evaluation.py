"""How well a Room controller does in the real worlds: random layouts, rooms, starts.

Training rooms (``RoomExitEnv``) are single rooms; this measures the controller where it
is used, in ``RoomEnv`` on layouts made by ``RoomLayout.random`` (grids of 3x3 to 10x10
rooms, every supported room size, up to three locks) and on the named layouts. A trial
is a random layout, room, start cell, held keys and opened locks (each key held with
probability 1/2, each lock of a held key opened with probability 1/2; keys not held lie
where the layout put them), and a direction:

- passable trials (a door, or a lock that is opened or whose key is held): the
  controller must enter the target room having collected the room's keys; its steps are
  compared with the shortest-path controller's from the same state (which includes the
  key detour);
- blocked trials (a wall, or a lock whose key is not held): it must fail, and leave the
  env exactly as it was.

Layouts are drawn from a pool (``layouts`` of them, made once per evaluation), since a
large random layout takes about a second to validate.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from random import Random
from typing import TYPE_CHECKING, Any

from ltl2pddl.errors import InputError
from skills.room.controllers import SkillResult, run_from_to
from skills.room.env import RoomEnv
from skills.room.layout import RoomLayout
from skills.room.local_view import MAX_ROOM_SIZE, MIN_ROOM_SIZE
from skills.room.snapshot import RoomSnapshot

if TYPE_CHECKING:
    from tqdm import tqdm

Controller = Callable[[RoomEnv, str, str], SkillResult]
"""What is evaluated: ``run_from_to`` or a ``LearnedRoomController``."""


@dataclass(frozen=True)
class SizeFigures:
    """The passable trials of one room size."""

    room_size: int
    trials: int
    successes: int
    steps: int
    shortest: int


@dataclass(frozen=True)
class ControllerEvaluation:
    """The figures of one evaluation (see the module doc).

    ``steps`` and ``shortest`` are summed over the successful passable trials, so
    ``step_ratio`` is mean steps over mean shortest-path steps on the same trials.
    ``unrestored`` counts failed attempts after which the env's state was not the one
    before the attempt (it must be 0).
    """

    trials: int
    successes: int
    key_trials: int
    key_successes: int
    steps: int
    shortest: int
    worst_ratio: float
    blocked_trials: int
    false_successes: int
    unrestored: int
    seconds: float
    by_size: tuple[SizeFigures, ...]

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0

    @property
    def step_ratio(self) -> float:
        return self.steps / self.shortest if self.shortest else float("nan")

    @property
    def mean_steps(self) -> float:
        return self.steps / self.successes if self.successes else float("nan")

    @property
    def mean_shortest(self) -> float:
        return self.shortest / self.successes if self.successes else float("nan")


    def acceptable(self) -> bool:
        """The acceptance figures of the shipped controller: at least 99% of passable
        trials, mean steps within 1.1x the shortest path's, and every blocked attempt a
        failure that left the env as it was."""
        return (self.success_rate >= SUCCESS_TARGET and self.step_ratio <= RATIO_TARGET
                and self.false_successes == 0 and self.unrestored == 0)

    def summary(self) -> str:
        """The figures in a few lines, as ``train-skill`` and ``bench skills`` print them."""
        lines = [
            f"passable: {self.successes}/{self.trials} entered the target room "
            f"({100 * self.success_rate:.1f}%; with a key to collect: "
            f"{self.key_successes}/{self.key_trials})",
            f"steps: {self.mean_steps:.2f} mean against {self.mean_shortest:.2f} for the "
            f"shortest path (ratio {self.step_ratio:.3f}, worst trial {self.worst_ratio:.2f})",
            f"blocked: {self.blocked_trials} attempts through walls or closed locks, "
            f"{self.false_successes} reported as successes, {self.unrestored} not restored",
        ]
        return "\n".join(lines)


SUCCESS_TARGET = 0.99
RATIO_TARGET = 1.1


def layout_pool(count: int, seed: int, room_sizes: Sequence[int]) -> list[RoomLayout]:
    """``count`` random layouts (3..10 rows and columns, 0..3 locks) plus the named ones."""
    rng = Random(seed)
    pool = [RoomLayout.named("counterexample"), RoomLayout.named("default")]
    for _ in range(count):
        rows, cols = rng.randint(3, 10), rng.randint(3, 10)
        n_locks = rng.randint(0, min(3, (rows * cols - 1) // 2))
        pool.append(RoomLayout.random(rows, cols, n_locks, seed=rng.randrange(2**32),
                                      room_size=rng.choice(list(room_sizes))))
    return pool


def random_state(rng: Random, layout: RoomLayout) -> RoomSnapshot:
    """A random state of ``layout``: room, held keys, opened locks, start cell."""
    room = rng.choice(layout.room_names)
    held = frozenset(c for c in layout.colors if rng.random() < 0.5)
    opened = frozenset(frozenset((a, b)) for a, b, c in layout.locks
                       if c in held and rng.random() < 0.5)
    lying = {layout.room_cell(r, off) for c, r, off in layout.keys if c not in held}
    cells = [c for c in layout.room_cells(room) if c not in lying]
    return RoomSnapshot(rng.choice(cells), room, held, opened, frozenset((room,)))


def passable(layout: RoomLayout, state: RoomSnapshot, target: str) -> bool:
    pair = frozenset((state.room, target))
    if pair in layout.walls:
        return False
    color = layout.lock_map.get(pair)
    return color is None or pair in state.opened or color in state.held


def evaluate_controller(controller: Controller, trials: int = 1000,
                        blocked_trials: int = 1000, seed: int = 0, layouts: int = 50,
                        room_sizes: Sequence[int] = tuple(range(MIN_ROOM_SIZE,
                                                                MAX_ROOM_SIZE + 1)),
                        progress: bool = False, with_keys: bool = False
                        ) -> ControllerEvaluation:
    """Run ``trials`` passable and ``blocked_trials`` blocked trials (see the module doc).

    ``with_keys`` draws only states with a key lying in the room (the detours the skill
    must make, rare among random states: about 2%)."""
    if trials < 0 or blocked_trials < 0 or layouts < 0:
        raise InputError("trials, blocked_trials and layouts must not be negative")
    start = time.perf_counter()
    pool = layout_pool(layouts, seed, room_sizes)
    envs = [RoomEnv(layout) for layout in pool]
    rng = Random(seed + 1)
    counts = _Counts()
    bar = _bar(trials + blocked_trials, progress)
    while counts.passable + counts.blocked < trials + blocked_trials:
        env = rng.choice(envs)
        state = random_state(rng, env.layout)
        if with_keys and not _keys_in(env.layout, state):
            continue
        target = rng.choice(env.layout.grid_neighbours(state.room))
        is_passable = passable(env.layout, state, target)
        if (counts.passable >= trials) if is_passable else (counts.blocked >= blocked_trials):
            continue
        env.set_snapshot(state)
        result = controller(env, state.room, target)
        if not result.success and env.get_snapshot() != state:
            counts.unrestored += 1
        if is_passable:
            counts.add_passable(env, state, target, result)
        else:
            counts.blocked += 1
            counts.false_successes += int(result.success)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return counts.figures(time.perf_counter() - start)


def _bar(total: int, progress: bool) -> tqdm[Any] | None:
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="evaluating room controller", unit="trial")


class _Counts:
    """Running totals of an evaluation."""

    def __init__(self) -> None:
        self.passable = self.successes = self.key_trials = self.key_successes = 0
        self.steps = self.shortest = 0
        self.worst = 0.0
        self.blocked = self.false_successes = self.unrestored = 0
        self.sizes: dict[int, list[int]] = {}

    def add_passable(self, env: RoomEnv, state: RoomSnapshot, target: str,
                     result: SkillResult) -> None:
        has_key = _keys_in(env.layout, state)
        self.passable += 1
        self.key_trials += int(has_key)
        size = self.sizes.setdefault(env.layout.room_size, [0, 0, 0, 0])
        size[0] += 1
        if not result.success:
            return
        env.set_snapshot(state)
        reference = run_from_to(env, state.room, target)
        if not reference.success:  # cannot happen on a valid layout; never hide it
            raise InputError(f"the shortest-path controller failed on {env.layout.name}: "
                             f"{reference.reason}")
        self.successes += 1
        self.key_successes += int(has_key)
        self.steps += result.steps
        self.shortest += reference.steps
        self.worst = max(self.worst, result.steps / reference.steps)
        size[1] += 1
        size[2] += result.steps
        size[3] += reference.steps

    def figures(self, seconds: float) -> ControllerEvaluation:
        by_size = tuple(SizeFigures(s, *v) for s, v in sorted(self.sizes.items()))
        return ControllerEvaluation(
            self.passable, self.successes, self.key_trials, self.key_successes, self.steps,
            self.shortest, self.worst, self.blocked, self.false_successes, self.unrestored,
            seconds, by_size)


def _keys_in(layout: RoomLayout, state: RoomSnapshot) -> bool:
    return any(room == state.room and c not in state.held for c, room, _ in layout.keys)
