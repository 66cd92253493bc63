"""Random high-level exploration: the paper's data collection, for any SymbolicWorld.

The policy mixes two uniform choices: with probability ``local_probability`` it
picks among the groundings the agent's skills offer where it stands, otherwise
among every grounding the skills could be asked for. The first makes long walks
(so rare events such as opening a lock appear); the second makes operators fail
because the agent is elsewhere, which is the only evidence that ``At(X)`` matters.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import TYPE_CHECKING

from tqdm.auto import tqdm

from ltl2pddl.core.symbols import GroundAction, Transition, Universe
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError

if TYPE_CHECKING:
    from ltl2pddl.backends import Backend

HELD_OUT_OFFSET = 10_000
"""Held-out data of a run seeded ``s`` use seed ``s + HELD_OUT_OFFSET``."""


def held_out_seed(seed: int) -> int:
    """The seed of the held-out data for a run whose training data used ``seed``.

    Far above every training seed the benchmarks use (0, 1, 2, ...), so held-out
    trajectories never repeat training ones, and the same for every benchmark, so
    their accuracies are measured on the same kind of data.
    """
    return seed + HELD_OUT_OFFSET


def collect_dataset(
    world: SymbolicWorld,
    trajectories: int,
    max_steps: int = 100,
    seed: int = 0,
    local_probability: float = 0.5,
    progress: bool = False,
    reset_seed: Callable[[int], int] | None = None,
    description: str = "collecting",
) -> Dataset:
    """Collect ``trajectories`` random walks of at most ``max_steps`` operators each.

    Failed operators are recorded with ``next_state == state`` (the world restores
    itself), as the learner needs them as negative examples. A trajectory ends early
    at a dead end, where the agent's skills offer nothing.
    """
    _check_arguments(trajectories, max_steps, local_probability)
    rng = random.Random(seed)
    draw_anywhere = _anywhere_sampler(world, rng)
    runs: list[tuple[Transition, ...]] = []
    failures = 0
    for k in tqdm(range(trajectories), desc=description, disable=not progress, unit="traj"):
        start = reset_seed(k) if reset_seed else rng.randrange(2**31)
        run, failed = _walk(world, rng, draw_anywhere, start, max_steps, local_probability)
        failures += failed
        runs.append(run)
    return Dataset(world.universe, tuple(runs), {
        "trajectories": trajectories, "max_steps": max_steps, "seed": seed,
        "local_probability": local_probability, "failed_steps": failures,
    })


def _check_arguments(trajectories: int, max_steps: int, local_probability: float) -> None:
    if trajectories < 1 or max_steps < 1:
        raise InputError("trajectories and max_steps must be at least 1")
    if not 0.0 <= local_probability <= 1.0:
        raise InputError(f"local_probability must lie in [0, 1], got {local_probability}")


def _walk(world: SymbolicWorld, rng: random.Random, draw_anywhere: Callable[[], GroundAction],
          reset_seed: int, max_steps: int, local_probability: float
          ) -> tuple[tuple[Transition, ...], int]:
    """One random trajectory and its failed operators; it ends early at a dead end, where
    the skills offer nothing."""
    state = world.reset(seed=reset_seed)
    steps: list[Transition] = []
    failures = 0
    for _ in range(max_steps):
        if rng.random() < local_probability:
            local = world.local_actions()
            if not local:
                break
            action = local[rng.randrange(len(local))]
        else:
            action = draw_anywhere()
        result = world.execute(action)
        failures += not result.success
        steps.append(Transition(state, action, result.state, result.cost))
        state = result.state
    return tuple(steps), failures


def _trajectory_rng(seed: int, k: int) -> random.Random:
    return random.Random(f"ltl2pddl-trajectory:{seed}:{k}")


def _walk_job(world: SymbolicWorld, job: tuple[int, int, int, float]
              ) -> tuple[tuple[tuple[Transition, ...], int], Universe]:
    """One trajectory on a worker's warm world (the backend's ``setup``)."""
    seed, k, max_steps, local_probability = job
    return _seeded_walk(world, seed, k, max_steps, local_probability), world.universe


def _seeded_walk(world: SymbolicWorld, seed: int, k: int, max_steps: int,
                 local_probability: float) -> tuple[tuple[Transition, ...], int]:
    rng = _trajectory_rng(seed, k)
    return _walk(world, rng, _anywhere_sampler(world, rng), rng.randrange(2**31), max_steps,
                 local_probability)


def collect_parallel(
    make_world: Callable[[], SymbolicWorld],
    trajectories: int,
    max_steps: int = 100,
    seed: int = 0,
    local_probability: float = 0.5,
    workers: int = 1,
    progress: bool = False,
    description: str = "collecting",
    backend: Backend | None = None,
) -> Dataset:
    """``collect_dataset`` for slow (simulated) worlds, over ``workers`` processes, or on
    ``backend`` (a Ray cluster: ``ltl2pddl.backends``).

    Each trajectory has its own random stream derived from ``(seed, k)``, so the data
    are the same whatever the number of workers or the backend (and with ``workers=1``,
    in-process). ``make_world`` must be picklable (a module-level function or a
    ``functools.partial`` of one); every worker builds one world with it and keeps it for
    all its trajectories, since starting a simulator is the slow part. Processes are
    spawned, not forked: physics engines and torch do not survive a fork. A trajectory
    whose worker died is walked again from its start; one that fails for good fails the
    collection with the reason (``JobsFailed``).
    """
    from ltl2pddl.backends import JobsFailed
    from ltl2pddl.backends.local import LocalBackend

    _check_arguments(trajectories, max_steps, local_probability)
    if workers < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    chosen = backend if backend is not None else LocalBackend(workers)
    jobs = [(seed, k, max_steps, local_probability) for k in range(trajectories)]
    runs: dict[int, tuple[tuple[Transition, ...], int]] = {}
    universe: Universe | None = None
    failed = []
    with tqdm(total=trajectories, desc=description, disable=not progress, unit="traj") as bar:
        for outcome in chosen.run(_walk_job, jobs, setup=make_world):
            if outcome.value is None:
                failed.append((f"trajectory {outcome.index}", outcome))
                continue
            runs[outcome.index], universe = outcome.value
            bar.update()
    if failed:
        raise JobsFailed(failed, trajectories)
    assert universe is not None
    ordered = tuple(runs[k][0] for k in range(trajectories))
    failures = sum(runs[k][1] for k in range(trajectories))
    return Dataset(universe, ordered, {
        "trajectories": trajectories, "max_steps": max_steps, "seed": seed,
        "local_probability": local_probability, "failed_steps": failures,
        "collection": "collect_parallel",
    })


def _anywhere_sampler(world: SymbolicWorld, rng: random.Random) -> Callable[[], GroundAction]:
    """Uniform draws from ``all_actions()``; worlds with millions of groundings (untyped
    PDDL) offer ``sample_action(rng)`` so that the list is never built."""
    sample = getattr(world, "sample_action", None)
    if callable(sample):
        return lambda: sample(rng)
    everywhere = world.all_actions()
    if not everywhere:
        raise InputError("the world offers no actions to explore")
    return lambda: everywhere[rng.randrange(len(everywhere))]
