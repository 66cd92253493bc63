"""A learned reaching skill for the Panda: goal-conditioned env, SAC+HER training, loader.

The scripted IK motions of ``BulletBlocksWorld`` are exact but hand-written; this module
is the learned counterpart the paper compares against. The env exposes the standard
goal-conditioned ``Dict`` observation so SB3's ``HerReplayBuffer`` can relabel goals,
which is what makes a sparse 1 cm reward learnable in a few thousand episodes.

Actions are Cartesian end-effector displacements executed through the same IK (gripper
pointing down) and position control as the scripted world, so a policy trained here
drives a ``BulletBlocksWorld`` arm unchanged (see ``reach``). Observations contain only
the end-effector position for the same reason: it is all both simulators share.

Imports of torch and stable-baselines3 are deferred to the functions that need them, so
loading the env (e.g. for tests or ``check_env``) stays cheap.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import pybullet as p
import pybullet_data
from gymnasium import spaces

from skills.blocks.pybullet_world import (
    ARM_JOINTS,
    DOWN,
    EE_LINK,
    FINGERS,
    HOME,
    LOWER,
    UPPER,
    BulletBlocksWorld,
)

if TYPE_CHECKING:
    from stable_baselines3 import SAC

DEFAULT_POLICY = Path(__file__).parent / "data" / "reach_sac.zip"
"""Where ``train_reach_policy`` saves and ``load_reach_policy`` looks by default."""

GOAL_LOW = np.array([0.30, -0.25, 0.05], dtype=np.float32)
GOAL_HIGH = np.array([0.60, 0.25, 0.35], dtype=np.float32)
"""Targets (and random starts) lie in this box over the table, inside the top-down
workspace of ``TABLE_SPOTS`` and high enough that the hand never hits the plane."""

MARGIN = 0.05
"""Commanded positions are clipped to the goal box grown by this much, so exploration
cannot drive the arm into the table or out of reach while goals stay reachable."""

MAX_STEP = 0.02
"""Largest displacement per axis per action (metres): small enough that one IK target
is tracked within the substeps, large enough to cross the box in ~25 steps."""

SUBSTEPS = 10
"""Physics steps (240 Hz) per action: lets position control settle on the IK target."""

THRESHOLD = 0.01
"""Success distance (1 cm), the precision a grasp above a 4 cm cube needs."""

EPISODE_STEPS = 50


def _ik(client: int, robot: int, target: np.ndarray) -> list[float]:
    """Arm joints putting the end effector at ``target`` pointing down (as the world's)."""
    q = p.calculateInverseKinematics(
        robot, EE_LINK, [float(v) for v in target], DOWN, lowerLimits=list(LOWER),
        upperLimits=list(UPPER),
        jointRanges=[u - lo for lo, u in zip(LOWER, UPPER, strict=True)],
        restPoses=list(HOME), maxNumIterations=60, residualThreshold=1e-4,
        physicsClientId=client)
    return list(q[:7])


def _ee(client: int, robot: int) -> np.ndarray:
    state = p.getLinkState(robot, EE_LINK, computeForwardKinematics=True,
                           physicsClientId=client)
    return np.asarray(state[4], dtype=np.float32)


def _act(client: int, robot: int, action: np.ndarray) -> None:
    """Move the end effector by ``action * MAX_STEP`` (clipped) via IK and physics."""
    delta = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0) * MAX_STEP
    target = np.clip(_ee(client, robot) + delta, GOAL_LOW - MARGIN, GOAL_HIGH + MARGIN)
    p.setJointMotorControlArray(robot, list(ARM_JOINTS), p.POSITION_CONTROL,
                                targetPositions=_ik(client, robot, target),
                                forces=[240.0] * 7, physicsClientId=client)
    for _ in range(SUBSTEPS):
        p.stepSimulation(physicsClientId=client)


def _obs(ee: np.ndarray, goal: np.ndarray) -> dict[str, np.ndarray]:
    return {"observation": ee.copy(), "achieved_goal": ee.copy(),
            "desired_goal": goal.astype(np.float32).copy()}


class PandaReachEnv(gym.Env[dict[str, Any], np.ndarray]):
    """Move the Panda's end effector to a random target within 1 cm (sparse reward).

    Each episode starts from a random end-effector position in the goal box (set
    kinematically), so the policy learns to reach from anywhere it may be left by
    another skill, not just from ``HOME``. Episodes never terminate, they are
    truncated after ``EPISODE_STEPS``: reaching is a "get there and stay" task, and
    HER relabelling assumes a fixed horizon.
    """

    metadata = {"render_modes": []}

    def __init__(self, max_steps: int = EPISODE_STEPS) -> None:
        self.max_steps = max_steps
        self.client = p.connect(p.DIRECT)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.loadURDF("plane.urdf", physicsClientId=self.client)
        self.robot = p.loadURDF("franka_panda/panda.urdf", (0, 0, 0), useFixedBase=True,
                                physicsClientId=self.client)
        box = spaces.Box(-2.0, 2.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {"observation": box, "achieved_goal": box, "desired_goal": box})
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.goal: np.ndarray = (GOAL_LOW + GOAL_HIGH) / 2
        self._t = 0

    def _set_joints(self, q: list[float] | tuple[float, ...]) -> None:
        for joint, angle in zip(ARM_JOINTS, q, strict=True):
            p.resetJointState(self.robot, joint, angle, physicsClientId=self.client)
        for finger in FINGERS:
            p.resetJointState(self.robot, finger, 0.04, physicsClientId=self.client)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray],
                                                               dict[str, Any]]:
        """Random start and goal; ``options={"goal": xyz}`` fixes the goal instead."""
        super().reset(seed=seed)
        start = self.np_random.uniform(GOAL_LOW, GOAL_HIGH).astype(np.float32)
        self._set_joints(HOME)
        for _ in range(3):  # IK from the current joints: repeat to converge on the start
            self._set_joints(_ik(self.client, self.robot, start))
        p.setJointMotorControlArray(
            self.robot, list(ARM_JOINTS), p.POSITION_CONTROL,
            targetPositions=[p.getJointState(self.robot, j, physicsClientId=self.client)[0]
                             for j in ARM_JOINTS],
            forces=[240.0] * 7, physicsClientId=self.client)
        if options is not None and "goal" in options:
            self.goal = np.asarray(options["goal"], dtype=np.float32)
        else:
            self.goal = self.np_random.uniform(GOAL_LOW, GOAL_HIGH).astype(np.float32)
        self._t = 0
        ee = _ee(self.client, self.robot)
        return _obs(ee, self.goal), {"is_success": self._success(ee)}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool,
                                                  dict[str, Any]]:
        _act(self.client, self.robot, action)
        self._t += 1
        ee = _ee(self.client, self.robot)
        info = {"is_success": self._success(ee)}
        reward = float(self.compute_reward(ee, self.goal, info))
        return _obs(ee, self.goal), reward, False, self._t >= self.max_steps, info

    def _success(self, ee: np.ndarray) -> bool:
        return bool(np.linalg.norm(ee - self.goal) < THRESHOLD)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """-1 unless within ``THRESHOLD``, else 0; works on single goals and batches.

        Vectorised because ``HerReplayBuffer`` relabels whole batches at once.
        """
        d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(d >= THRESHOLD).astype(np.float32)

    def close(self) -> None:
        """Disconnect this env's own physics client (other clients are untouched)."""
        if p.isConnected(self.client):
            p.disconnect(self.client)


def evaluate(model: SAC, env: PandaReachEnv, episodes: int = 100, seed: int = 0) -> float:
    """Fraction of episodes (deterministic policy) ending within ``THRESHOLD``."""
    hits = 0
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        hits += bool(info["is_success"])
    return hits / episodes


def train_reach_policy(steps: int = 30_000, seed: int = 0, path: Path | str = DEFAULT_POLICY,
                       progress: bool = True) -> float:
    """Train SAC+HER on ``PandaReachEnv``, save to ``path``, return the success rate.

    The rate is over 100 fresh evaluation episodes (seeds disjoint from training's
    start), so it is what ``load_reach_policy`` users can expect.
    """
    import torch
    from stable_baselines3 import SAC, HerReplayBuffer

    torch.set_num_threads(2)
    env = PandaReachEnv()
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                learning_starts=1000, policy_kwargs={"net_arch": [256, 256]}, gamma=0.95,
                seed=seed, verbose=0)
    start = time.perf_counter()
    model.learn(steps, progress_bar=progress)
    if progress:
        print(f"trained {steps} steps in {time.perf_counter() - start:.0f} s")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    model.save(path, exclude=["replay_buffer"])
    rate = evaluate(model, env, 100, seed=10_000 + seed)
    env.close()
    return rate


def load_reach_policy(path: Path | str | None = None) -> SAC:
    """The shipped (or given) policy, through SB3's own loader; no env is attached.

    ``HerReplayBuffer`` refuses to be rebuilt without an env, and acting needs no
    buffer, so SB3's ``custom_objects`` swaps in a one-slot plain buffer; opening a
    second simulator just to satisfy the loader would be wasteful.
    """
    from stable_baselines3 import SAC

    return SAC.load(DEFAULT_POLICY if path is None else path, device="cpu",
                    custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {},
                                    "buffer_size": 1})


def reach(env_or_world: PandaReachEnv | BulletBlocksWorld, target: tuple[float, float, float]
          | np.ndarray, policy: SAC, max_steps: int = EPISODE_STEPS) -> bool:
    """Drive the end effector to ``target`` with ``policy``; True if within 1 cm.

    Works on a ``PandaReachEnv`` (from wherever its arm is) and on a
    ``BulletBlocksWorld`` arm, since both share the Panda, the IK and the observation.
    It stops as soon as the target is reached so the arm is not dithered afterwards.
    """
    goal = np.asarray(target, dtype=np.float32)
    if isinstance(env_or_world, PandaReachEnv):
        client, robot = env_or_world.client, env_or_world.robot
        env_or_world.goal = goal
    else:
        client, robot = env_or_world.client, env_or_world.robot
    for _ in range(max_steps):
        ee = _ee(client, robot)
        if np.linalg.norm(ee - goal) < THRESHOLD:
            return True
        action, _ = policy.predict(_obs(ee, goal), deterministic=True)
        _act(client, robot, action)
    return bool(np.linalg.norm(_ee(client, robot) - goal) < THRESHOLD)
