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

from tqdm.auto import tqdm

from ltl2pddl.dataset import Dataset
from ltl2pddl.symbolic import GroundAction, Transition
from ltl2pddl.world import SymbolicWorld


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
    if trajectories < 1 or max_steps < 1:
        raise ValueError("trajectories and max_steps must be at least 1")
    if not 0.0 <= local_probability <= 1.0:
        raise ValueError(f"local_probability must lie in [0, 1], got {local_probability}")
    rng = random.Random(seed)
    draw_anywhere = _anywhere_sampler(world, rng)
    runs: list[tuple[Transition, ...]] = []
    failures = 0
    for k in tqdm(range(trajectories), desc=description, disable=not progress, unit="traj"):
        state = world.reset(seed=reset_seed(k) if reset_seed else rng.randrange(2**31))
        steps: list[Transition] = []
        for _ in range(max_steps):
            if rng.random() < local_probability:
                local = world.local_actions()
                if not local:
                    break  # a dead end: nothing the agent can do here will succeed
                action = local[rng.randrange(len(local))]
            else:
                action = draw_anywhere()
            result = world.execute(action)
            failures += not result.success
            steps.append(Transition(state, action, result.state, result.cost))
            state = result.state
        runs.append(tuple(steps))
    return Dataset(
        world.universe,
        tuple(runs),
        {
            "trajectories": trajectories,
            "max_steps": max_steps,
            "seed": seed,
            "local_probability": local_probability,
            "failed_steps": failures,
        },
    )


def _anywhere_sampler(world: SymbolicWorld, rng: random.Random) -> Callable[[], GroundAction]:
    """Uniform draws from ``all_actions()``; worlds with millions of groundings (untyped
    PDDL) offer ``sample_action(rng)`` so that the list is never built."""
    sample = getattr(world, "sample_action", None)
    if callable(sample):
        return lambda: sample(rng)
    everywhere = world.all_actions()
    if not everywhere:
        raise ValueError("the world offers no actions to explore")
    return lambda: everywhere[rng.randrange(len(everywhere))]
