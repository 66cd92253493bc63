"""The learned reaching skill: a valid goal-conditioned env and a shipped policy that works."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from skills.blocks.reach import (
    DEFAULT_POLICY,
    GOAL_HIGH,
    GOAL_LOW,
    THRESHOLD,
    PandaReachEnv,
    load_reach_policy,
    reach,
)

pytestmark = pytest.mark.pybullet


@pytest.fixture(scope="module")
def env() -> Iterator[PandaReachEnv]:
    """One simulator for the module: connecting and loading the Panda is the slow part."""
    e = PandaReachEnv()
    yield e
    e.close()


def test_env_passes_gymnasium_checker(env: PandaReachEnv) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(env, skip_render_check=True)


def test_compute_reward_is_vectorised_and_sparse(env: PandaReachEnv) -> None:
    desired = np.zeros((4, 3), dtype=np.float32)
    achieved = np.array([[0, 0, 0], [0.004, 0, 0], [0, 0.006, 0], [0.3, 0.3, 0.3]],
                        dtype=np.float32)
    reward = env.compute_reward(achieved, desired, [{}] * 4)
    assert reward.shape == (4,)
    assert reward.tolist() == [0.0, 0.0, -1.0, -1.0]
    assert float(env.compute_reward(achieved[3], desired[3], {})) == -1.0
    assert float(env.compute_reward(achieved[0], desired[0], {})) == 0.0


def test_step_reward_matches_compute_reward(env: PandaReachEnv) -> None:
    obs, _ = env.reset(seed=3)
    obs, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
    assert not terminated and not truncated
    assert reward == float(env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
    assert np.all(obs["desired_goal"] >= GOAL_LOW) and np.all(obs["desired_goal"] <= GOAL_HIGH)


def test_shipped_policy_reaches_random_targets(env: PandaReachEnv) -> None:
    """The shipped files (rebuilt, never unpickled) hit >= 90% of 20 targets at 5 mm."""
    assert DEFAULT_POLICY.is_file()
    policy = load_reach_policy()
    rng = np.random.default_rng(123)
    hits = 0
    for i in range(20):
        env.reset(seed=1000 + i)
        target = rng.uniform(GOAL_LOW, GOAL_HIGH)
        ok = reach(env, target, policy)
        # the arm really is there, not just reported so
        assert ok == bool(np.linalg.norm(env.ee_position() - target) < THRESHOLD)
        hits += ok
    assert hits >= 18, f"reached only {hits}/20 targets"


def test_import_skills_blocks_stays_light() -> None:
    import subprocess
    import sys

    code = ("import sys, skills.blocks; "
            "assert 'pybullet' not in sys.modules and 'torch' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
