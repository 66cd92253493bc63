"""The PyBullet subset of the experiments: the same jobs as on the twin, in physics."""

from __future__ import annotations

import pytest

from ltl2pddl.app.experiments.baselines import BaselineJob, run_baseline
from ltl2pddl.app.experiments.ours import OursJob, run_ours

pytestmark = pytest.mark.pybullet


def test_a_baseline_learns_in_pybullet_what_it_learns_on_the_twin() -> None:
    """The twin is the Reacher's true semantics: where no skill fails, Q-learning's seeded
    exploration meets the same outcomes in PyBullet and so writes the same rows."""
    twin = BaselineJob("reacher", "sequential", 0, "q-learning", 0, 20, 150, 50, 50, 2)
    physical = BaselineJob("reacher", "sequential", 0, "q-learning", 0, 20, 150, 50, 50, 2,
                           physics=True)
    assert physical.key.startswith("physical_") and physical.key != twin.key
    rows = run_baseline(physical)
    assert [r["steps"] for r in rows] == [0, 50, 100, 150, 0, 50]
    assert rows == run_baseline(twin)


def test_ours_follows_the_first_tasks_in_pybullet_from_its_own_data() -> None:
    job = OursJob("reacher", 0, (100,), tasks=20, episodes=1, physics=True, evaluated=1)
    rows = run_ours(job)
    assert [(r["family"], r["split"], r["task"]) for r in rows] == [
        (f, s, 0) for f in ("sequential", "or_sequential", "recursive") for s in ("train", "new")]
    assert all(r["steps"] == 100 for r in rows)
    assert sum(r["successes"] for r in rows) == len(rows)



def test_the_blocks_twin_is_the_panda_in_pybullet() -> None:
    """The blocks twin's failure rate is zero because the Panda's skills failed 0 of 3,000
    times in random walks (``ltl2pddl bench twin-rates``). So, step by step, a random walk
    over the groundings (mostly applicable ones, so that the arm moves) has the same
    outcomes and labels in PyBullet as on the twin the experiments run on."""
    import random

    from ltl2pddl.app.experiments.domains import BLOCKS_MEASURED_FAILURE_RATE, twin_world, world_of

    assert BLOCKS_MEASURED_FAILURE_RATE == 0.0
    rng = random.Random(0)
    moved = 0
    with world_of("blocks", True) as physics, twin_world("blocks") as twin:
        for episode in range(2):
            assert physics.reset(episode) == twin.reset(episode)
            for _ in range(15):
                offered = physics.local_actions() if rng.random() < 0.8 else physics.all_actions()
                action = rng.choice(offered)
                real, symbolic = physics.execute(action), twin.execute(action)
                assert (real.success, real.state) == (symbolic.success, symbolic.state), action
                moved += real.success
    assert moved >= 15
