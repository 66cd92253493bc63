"""A learned reaching skill for the Panda: goal-conditioned env, SAC+HER training, loader.

The scripted IK motions of ``BulletBlocksWorld`` are exact but hand-written; this module
is the learned counterpart the paper compares against. The env exposes the standard
goal-conditioned ``Dict`` observation so SB3's ``HerReplayBuffer`` can relabel goals,
which is what makes a sparse 5 mm reward learnable in a few thousand episodes.

Actions are Cartesian end-effector displacements executed through the same IK (gripper
pointing down) and position control as the scripted world (both from ``skills.blocks.arm``),
so a policy trained here drives a ``BulletBlocksWorld`` arm unchanged (see ``reach``).
Observations contain only the end-effector position for the same reason: it is all both
simulators share.

Policies are saved and loaded without unpickling (``skills.blocks.policy_files``): a
JSON description and a torch state dict. An SB3 zip loads only if the caller trusts it.

Imports of torch and stable-baselines3 are deferred to the functions that need them, so
loading the env (e.g. for tests or ``check_env``) stays cheap.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ltl2pddl.data.collect import held_out_seed
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError, NoSuchFile
from skills.blocks.arm import (
    ARM_JOINTS,
    FINGERS,
    HOME,
    Arm,
    arm_ik,
    command_arm,
    ee_position,
    load_panda,
)
from skills.blocks.bullet import p, pybullet_data
from skills.common.policy_files import check_target
from skills.common.progress import progress_callback
from skills.common.sb3_logger import silence

if TYPE_CHECKING:
    from stable_baselines3 import SAC

DEFAULT_POLICY = Path(__file__).parent / "data" / "reach_sac.json"
"""Where ``load_reach_policy`` looks by default: the description; its weights are
``reach_sac.pt`` beside it."""

GOAL_LOW = np.array([0.28, -0.34, 0.02], dtype=np.float32)
GOAL_HIGH = np.array([0.65, 0.34, 0.40], dtype=np.float32)
"""Targets (and random starts) lie in this box over the table: it covers every
``TABLE_SPOTS`` grasp (a table cube's grasp point is 2.5 cm up) and the travel height
of towers of up to six cubes, so the blocks skills never ask for a goal outside it."""

MARGIN = 0.04
CLIP_LOW = np.array([GOAL_LOW[0] - MARGIN, GOAL_LOW[1] - MARGIN, 0.012], dtype=np.float32)
CLIP_HIGH = GOAL_HIGH + MARGIN
"""Commanded positions are clipped to the goal box grown by ``MARGIN`` (but never below
1.2 cm, where the fingertips would press on the table), so exploration cannot drive the
arm into the table or out of reach while every goal stays reachable."""

MAX_STEP = 0.02
"""Largest displacement per axis per action (metres): small enough that one IK target
is tracked within the substeps, large enough to cross the box in ~25 steps."""

SUBSTEPS = 10
"""Physics steps (240 Hz) per action: lets position control settle on the IK target."""

THRESHOLD = 0.005
"""Success distance (5 mm). 1 cm is enough to grasp a 4 cm cube, but a placement error
adds to the grasp's offset, and on a tower of six the errors add up; 5 mm trains in
40k steps as 1 cm does in 30k."""

EPISODE_STEPS = 50


def commanded_target(ee: np.ndarray, action: np.ndarray) -> np.ndarray:
    """Where an action sends the hand: ``action * MAX_STEP`` away, clipped to the box."""
    delta = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0) * MAX_STEP
    return np.clip(ee + delta, CLIP_LOW, CLIP_HIGH)


def act(arm: Arm, action: np.ndarray) -> None:
    """One action on any ``Arm`` (this env, or a ``BulletBlocksWorld``): IK, physics."""
    arm.command_arm(arm.ik(commanded_target(arm.ee_position(), action)))
    arm.simulate(SUBSTEPS)


def policy_step(policy: SAC, arm: Arm, ee: np.ndarray, goal: np.ndarray) -> None:
    """Let the deterministic policy take one action towards ``goal``."""
    action, _ = policy.predict(_obs(ee, goal), deterministic=True)
    act(arm, action)


def _obs(ee: np.ndarray, goal: np.ndarray) -> dict[str, np.ndarray]:
    return {"observation": ee.copy(), "achieved_goal": ee.copy(),
            "desired_goal": goal.astype(np.float32).copy()}


class PandaReachEnv(gym.Env[dict[str, Any], np.ndarray]):
    """Move the Panda's end effector to a random target within 5 mm (sparse reward).

    Each episode starts from a random end-effector position in the goal box (set
    kinematically), so the policy learns to reach from anywhere it may be left by
    another skill, not just from ``HOME``. Episodes never terminate, they are
    truncated after ``EPISODE_STEPS``: reaching is a "get there and stay" task, and
    HER relabelling assumes a fixed horizon.
    """

    metadata = {"render_modes": []}

    def __init__(self, max_steps: int = EPISODE_STEPS, threshold: float = THRESHOLD) -> None:
        self.max_steps = max_steps
        self.threshold = threshold
        self.client = p.connect(p.DIRECT)
        self._closed = False
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.loadURDF("plane.urdf", physicsClientId=self.client)
        self.robot = load_panda(self.client)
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
            self._set_joints(self.ik(start))
        self.command_arm([p.getJointState(self.robot, j, physicsClientId=self.client)[0]
                          for j in ARM_JOINTS])
        if options is not None and "goal" in options:
            self.goal = np.asarray(options["goal"], dtype=np.float32)
        else:
            self.goal = self.np_random.uniform(GOAL_LOW, GOAL_HIGH).astype(np.float32)
        self._t = 0
        ee = self.ee_position()
        return _obs(ee, self.goal), {"is_success": self._success(ee)}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool,
                                                  dict[str, Any]]:
        act(self, action)
        self._t += 1
        ee = self.ee_position()
        info = {"is_success": self._success(ee)}
        reward = float(self.compute_reward(ee, self.goal, info))
        return _obs(ee, self.goal), reward, False, self._t >= self.max_steps, info

    # ---- Arm (shared with BulletBlocksWorld, so one policy drives both) ----------------

    def ee_position(self) -> np.ndarray:
        return ee_position(self.client, self.robot)

    def ik(self, target: tuple[float, float, float] | np.ndarray) -> list[float]:
        return arm_ik(self.client, self.robot, target)

    def command_arm(self, q: list[float]) -> None:
        command_arm(self.client, self.robot, q)

    def simulate(self, steps: int) -> None:
        for _ in range(steps):
            p.stepSimulation(physicsClientId=self.client)

    def _success(self, ee: np.ndarray) -> bool:
        return bool(np.linalg.norm(ee - self.goal) < self.threshold)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """-1 unless within ``THRESHOLD``, else 0; works on single goals and batches.

        Vectorised because ``HerReplayBuffer`` relabels whole batches at once.
        """
        d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(d >= self.threshold).astype(np.float32)

    def close(self) -> None:
        """Disconnect this env's own physics client (other clients are untouched); idempotent.

        A flag, not ``p.isConnected``, decides: PyBullet reuses client ids, so a second
        ``close`` could otherwise disconnect a newer simulator.
        """
        if not self._closed:
            self._closed = True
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


@dataclass(frozen=True)
class TrainingReport:
    steps: int
    seconds: float
    success_rate: float
    """Over 100 evaluation episodes with seeds disjoint from training's."""
    path: Path


def train_reach_policy(steps: int = 40_000, seed: int = 0, path: Path | str = DEFAULT_POLICY,
                       progress: bool = True, threshold: float = THRESHOLD,
                       threads: int = 2, overwrite: bool = False) -> TrainingReport:
    """Train SAC+HER on ``PandaReachEnv``, evaluate, and save the policy to ``path`` (a
    ``.json`` description, with its ``.pt`` weights beside it).

    The files are written only after training and evaluation finished, atomically, and
    existing ones are kept unless ``overwrite`` (a user's policy is never lost to a
    half-finished run); both are checked before training starts.
    """
    import torch
    from stable_baselines3 import SAC, HerReplayBuffer

    from skills.blocks.policy_files import save_policy

    target = Path(path)
    check_target(target, overwrite)
    torch.set_num_threads(threads)
    env = PandaReachEnv(threshold=threshold)
    model = silence(SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                learning_starts=1000, policy_kwargs={"net_arch": [256, 256]}, gamma=0.95,
                seed=seed, verbose=0))
    start = time.perf_counter()
    bar = progress_callback(steps, "training reach (SAC+HER)", window=50) if progress else None
    model.learn(steps, callback=bar)
    seconds = time.perf_counter() - start
    rate = evaluate(model, env, 100, seed=held_out_seed(seed))
    env.close()
    save_policy(model, target, overwrite=overwrite, threshold=threshold, steps=steps, seed=seed,
                success_rate=rate)
    return TrainingReport(steps, seconds, rate, target)


def load_reach_policy(path: Path | str | None = None, trust: bool = False) -> SAC:
    """The shipped (or given) policy, rebuilt without unpickling; no env is attached.

    ``path`` is the ``.json`` description (its ``.pt`` weights, or a name without suffix,
    are accepted too). An SB3 ``.zip`` is unpickled by SB3's loader, which can run any
    code in it, so it is refused unless ``trust``.
    """
    from skills.blocks.policy_files import UNTRUSTED_ZIP, load_policy, load_sb3_zip

    source = _description_path(Path(DEFAULT_POLICY if path is None else path))
    if not source.is_file():
        raise NoSuchFile(f"{source}: no such policy file; train one with `ltl2pddl train-skill`")
    if source.suffix == ".zip":
        if not trust:
            raise InputError(f"{source} is an SB3 .zip: {UNTRUSTED_ZIP}")
        model = load_sb3_zip(source)
    elif source.suffix == ".json":
        model, _ = load_policy(source)
    else:
        raise FileFormatError(f"{source}: expected a policy description (.json) or, trusted, "
                              "an SB3 .zip")
    _check_reach_spaces(model, source)
    return model


def _description_path(source: Path) -> Path:
    """The description a path means: itself, or the ``.json`` beside given ``.pt`` weights
    (or beside a name without a suffix)."""
    if source.suffix == ".pt" or (source.suffix == "" and source.with_suffix(".json").is_file()):
        return source.with_suffix(".json")
    return source


def _check_reach_spaces(model: SAC, source: Path) -> None:
    """A policy of another task would act on the wrong numbers: its spaces must be
    ``PandaReachEnv``'s (3-d hand position, achieved and desired goal; 3-d action)."""
    from gymnasium import spaces as s

    obs = model.observation_space
    keys = {"observation", "achieved_goal", "desired_goal"}
    if not isinstance(obs, s.Dict) or set(obs.spaces) != keys or any(
            sub.shape != (3,) for sub in obs.spaces.values()):
        raise FileFormatError(f"{source}: observation_space: expected the reaching env's, a "
                              f"Dict of 3-d {', '.join(sorted(keys))}, got {obs}")
    if not isinstance(model.action_space, s.Box) or model.action_space.shape != (3,):
        raise FileFormatError(f"{source}: action_space: expected a 3-d Box, "
                              f"got {model.action_space}")


def reach(arm: Arm, target: tuple[float, float, float] | np.ndarray, policy: SAC,
          max_steps: int = EPISODE_STEPS, tolerance: float = THRESHOLD) -> bool:
    """Drive the hand of any ``Arm`` to ``target`` with ``policy``; True if within ``tolerance``.

    It stops as soon as the target is reached so the arm is not dithered afterwards.
    """
    goal = np.asarray(target, dtype=np.float32)
    for _ in range(max_steps):
        ee = arm.ee_position()
        if np.linalg.norm(ee - goal) < tolerance:
            return True
        policy_step(policy, arm, ee, goal)
    return bool(np.linalg.norm(arm.ee_position() - goal) < tolerance)


def policy_argument(path: str | None, trust: bool = False) -> str | None:
    """A command line's ``--policy``, checked before any work, as every process may load it.

    A description is validated and its weights matched to it and read with torch's safe
    loader (a pickle holding objects is refused here, not in a worker half a minute on);
    an SB3 zip is refused unless ``trust``, and then converted once into a private
    temporary folder, so that processes spawned later load the safe format and need no
    trust of their own. ``None`` stays ``None`` (the shipped policy).
    """
    from skills.blocks.policy_files import UNTRUSTED_ZIP, read_description, trusted_copy
    from skills.common.policy_files import check_weights

    if path is None:
        return None
    source = _description_path(Path(path))
    if source.is_dir():
        raise InputError(f"--policy {path}: is a folder, not a policy file")
    if not source.is_file():
        raise NoSuchFile(f"--policy {path}: no such policy file; train one with "
                         "`ltl2pddl train-skill`")
    if source.suffix == ".zip":
        if not trust:
            raise InputError(f"--policy {path} is an SB3 .zip: {UNTRUSTED_ZIP}")
        converted = trusted_copy(source)
        load_reach_policy(converted)  # a zip of another task is refused here, not in a worker
        return str(converted)
    if source.suffix != ".json":
        raise FileFormatError(f"--policy {path}: expected a policy description (.json) or, "
                              "with --trust-policy, an SB3 .zip")
    check_weights(read_description(source), source)
    return str(source)
