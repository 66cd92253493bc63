"""The Reacher's low level as a goal-conditioned gymnasium env, and what it shares with the world.

``ReacherGoalEnv`` is where a reaching policy will be trained (SAC + HER, as
``skills.blocks.reach`` does for the Panda): the standard goal-conditioned ``Dict``
observation (``observation``, ``achieved_goal``, ``desired_goal``) and a vectorised
``compute_reward`` let SB3's ``HerReplayBuffer`` relabel goals. ``ReacherWorld`` drives its
arm through the same ``observe`` and the same control step (``SUBSTEPS`` physics steps
under one bounded torque action), so a controller written against this env, the IK + PD
fallback or a learned policy, runs unchanged in the world.

- Observation: cos and sin of both joint angles (the shoulder turns without limit, so its
  angle is only meaningful modulo 2 pi), both joint speeds, and the fingertip's (x, y).
- Goals: the fingertip's (x, y) (achieved) and the target's (desired).
- Action: two torques in [-1, 1], times ``TORQUE_LIMIT`` N m, held for one control step.
- Reward: 0 within ``THRESHOLD`` of the goal, -1 otherwise. Episodes are truncated, never
  terminated: reaching is "get there and stay", and with -1 for every step away the best
  policy arrives fast and then stops, which is what a visit (a stop at the ball) needs.
"""

from __future__ import annotations

import math
import random
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from skills.blocks.bullet import p
from skills.reacher.arm import (
    ELBOW_LIMIT,
    MAX_JOINT_SPEED,
    REACH,
    TIME_STEP,
    ArmState,
    ReacherArm,
)
from skills.reacher.layout import random_annulus_point

SUBSTEPS = 4
"""Physics steps (240 Hz) per control step: the controller acts at 60 Hz, the rate at
which the IK + PD gains were tuned (``skills.reacher.controllers``)."""
CONTROL_DT = SUBSTEPS * TIME_STEP
EPISODE_STEPS = 100
"""Control steps per training episode (1.7 s): the IK + PD controller settled from every
start within 80 (1.33 s) in 1000 trials (see ``skills.reacher.evaluation``)."""
THRESHOLD = 0.01
"""Success distance of the env's reward (1 cm): half the world's visit radius, so a policy
that earns the reward stops well inside a ball."""
SETTLE_TOLERANCE = 0.005
SETTLE_SPEED = 0.01
"""A reach is over once the fingertip is within 5 mm of the goal and slower than 1 cm/s:
both inside what registers a visit (2 cm, 2 cm/s), so a settled reach of an unlocked ball
always counts, with margin."""
START_ELBOW = ELBOW_LIMIT - 0.2
"""Random starts bend the elbow at most this far (rad), clear of its ±3 rad stops."""

_OBS_BOUND = np.array([1, 1, 1, 1, MAX_JOINT_SPEED, MAX_JOINT_SPEED, REACH + 0.01,
                       REACH + 0.01], dtype=np.float32)


def observe(state: ArmState, goal: tuple[float, float] | np.ndarray) -> dict[str, np.ndarray]:
    """The goal-conditioned observation of ``state`` with target ``goal``."""
    (a, b), (va, vb) = state.q, state.qd
    obs = np.array([math.cos(a), math.sin(a), math.cos(b), math.sin(b), va, vb, *state.tip],
                   dtype=np.float32)
    return {"observation": np.clip(obs, -_OBS_BOUND, _OBS_BOUND),
            "achieved_goal": np.asarray(state.tip, dtype=np.float32),
            "desired_goal": np.asarray(goal, dtype=np.float32).copy()}


def joints_of(observation: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Joint angles (shoulder in [-pi, pi]) and speeds back from an ``observation`` vector."""
    o = np.asarray(observation, dtype=np.float64)
    q = (math.atan2(o[1], o[0]), math.atan2(o[3], o[2]))
    return q, (float(o[4]), float(o[5]))


def settled(state: ArmState, goal: tuple[float, float] | np.ndarray) -> bool:
    return (math.dist(state.tip, (float(goal[0]), float(goal[1]))) < SETTLE_TOLERANCE
            and state.speed < SETTLE_SPEED)


def random_joints(rng: random.Random) -> tuple[float, float]:
    """A start pose: any shoulder angle, the elbow anywhere clear of its stops."""
    return (rng.uniform(-math.pi, math.pi), rng.uniform(-START_ELBOW, START_ELBOW))


class ReacherGoalEnv(gym.Env[dict[str, Any], np.ndarray]):
    """Bring the fingertip to a random target in the balls' annulus (sparse reward).

    Starts are random poses at rest, goals uniform over the annulus where balls lie
    (``skills.reacher.layout``), so a policy learns to reach any ball from wherever another
    skill left the arm. ``reset(options={"goal": (x, y), "joints": (q0, q1)})`` fixes either.
    """

    metadata = {"render_modes": []}

    def __init__(self, max_steps: int = EPISODE_STEPS, threshold: float = THRESHOLD) -> None:
        self.max_steps = max_steps
        self.threshold = threshold
        self.client = p.connect(p.DIRECT)
        self._closed = False
        self.arm = ReacherArm(self.client)
        goal_box = spaces.Box(-(REACH + 0.01), REACH + 0.01, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Dict({
            "observation": spaces.Box(-_OBS_BOUND, _OBS_BOUND, dtype=np.float32),
            "achieved_goal": goal_box,
            "desired_goal": goal_box,
        })
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.goal = np.zeros(2, dtype=np.float32)
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        rng = random.Random(int(self.np_random.integers(2**31)))
        options = options or {}
        q = options.get("joints", random_joints(rng))
        self.arm.set_joints((float(q[0]), float(q[1])))
        goal = options.get("goal", random_annulus_point(rng))
        self.goal = np.asarray(goal, dtype=np.float32)
        self._t = 0
        state = self.arm.state()
        return observe(state, self.goal), {"is_success": self._success(state)}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool,
                                                  dict[str, Any]]:
        for _ in range(SUBSTEPS):
            self.arm.step(action)
        self._t += 1
        state = self.arm.state()
        info = {"is_success": self._success(state)}
        obs = observe(state, self.goal)
        reward = float(self.compute_reward(obs["achieved_goal"], self.goal, info))
        return obs, reward, False, self._t >= self.max_steps, info

    def _success(self, state: ArmState) -> bool:
        return math.dist(state.tip, (float(self.goal[0]), float(self.goal[1]))) < self.threshold

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """-1 unless within ``threshold``, else 0; on single goals and on batches (HER
        relabels whole batches at once)."""
        d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(d >= self.threshold).astype(np.float32)

    def close(self) -> None:
        """Disconnect this env's own client; idempotent. A flag, not ``p.isConnected``,
        decides: PyBullet reuses client ids, so a second close could hit a newer one."""
        if not self._closed:
            self._closed = True
            p.disconnect(self.client)
