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
