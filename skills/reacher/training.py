"""Training the Reacher's reaching policy: SAC + ``HerReplayBuffer`` on ``ReacherGoalEnv``.

One goal-conditioned policy serves every ball: its goal is the target's (x, y), and
training goals are uniform over the annulus where balls lie, from random start poses at
rest, so it reaches any ball from wherever the previous skill left the arm. The network
([256, 256] for actor and critics) reads the env's observation scaled to unit size
(``skills.reacher.encoding``; ``ReachTrainingEnv`` is the env as the network sees it).

A visit is a *stop* (``skills.reacher.world``: within 2 cm of the ball, slower than 2 cm/s)
and a reach ends once the fingertip is settled (within 5 mm, slower than 1 cm/s). The
reward is sparse: 0 on a control step that ends within ``threshold`` = 5 mm of the goal,
-1 otherwise, over episodes of 100 control steps that are truncated, never terminated. It
says nothing about speed, yet the policy learns to stop: every step outside the 5 mm costs,
so the best policy arrives and stays, and staying is stopping. Of 60 random env reaches
with the shipped policy, 59 settled, within 55 control steps; from the 60th start the
policy's action is zero and the arm never moves (the goal lies 25 cm away, behind the
shoulder).

What was measured (seed 0, one torch thread; the world's reaches, 100 single reaches and
20 chains of five on evaluation seed 7, unless said), in env steps (control steps, 60 Hz):

- the shipped settings (``DEFAULT_SETTINGS``: gamma 0.95, learning rate 1e-3, tau 0.05,
  5 mm): 82% at 6k, 98% at 12k, 100% from 36k; chains 7/20 at 6k, 20/20 from 36k. For
  the benchmark's 200 reaches and 50 chains (seed 0) see ``skills.reacher.evaluation``;
- the same on the env's raw observation (metres and rad/s, no scaling): 0% at 6k, 3% at
  12k, 31% at 18k, 83% at 24k (chains 3/20). The scaling of ``skills.reacher.encoding``
  is what makes 60k steps enough;
- SB3's SAC defaults (learning rate 3e-4, tau 0.005) with gamma 0.98, 5 mm: 0% at 18k on
  the raw observation;
- a 1 cm threshold (the env's default), shipped settings otherwise: 97% at 6k and 100%
  from 30k, but the policy then stops anywhere within 1 cm: of 60 env reaches at 60k, 7
  did not settle (five at rest 5 to 8 mm from the goal). Such a reach counts as a visit
  but runs to the world's 240-step limit: 45 to 73 control steps per reach on average
  from 30k on, against 32 to 40 at 5 mm;
- asking for the stop in the reward as well (``stop_speed`` = 1 cm/s; the speed travels in
  ``info`` so that HER can relabel): 0% at 6k with the shipped settings, 0% at 18k (scaled)
  and at 30k (raw) with SB3's. With random exploration the fingertip is almost never that
  slow, so relabelled goals almost never earn a reward. The option is kept for experiments.

The shipped policy is ``retrain_reacher_policy(steps=60_000, seed=0)``: training took
1036 s (17 minutes) on one core at nice 19, with an engine benchmark and tests sharing the
machine for part of it; measuring the 200 reaches and 50 chains afterwards, 5 s. A run is
reproducible for a seed and one torch thread: a second ``train_reacher_policy(60_000,
seed=0)`` gave the shipped weights bit for bit (more threads may sum in another order, and
one is also the fastest for networks this small on a shared machine).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ltl2pddl.errors import expect_int
from skills.common.progress import progress_callback
from skills.common.sb3_logger import silence
from skills.reacher.encoding import encode, encoded_space, goal_distance
from skills.reacher.env import (
    SETTLE_TOLERANCE,
    SUBSTEPS,
    ReacherGoalEnv,
    observe,
)
from skills.reacher.policy_file import DEFAULT_POLICY

if TYPE_CHECKING:
    from stable_baselines3 import SAC

    from skills.reacher.evaluation import ReachReport

NET_ARCH = (256, 256)
DEFAULT_STEPS = 60_000
"""Env steps of the shipped policy's training (see ``DEFAULT_SETTINGS``)."""


@dataclass(frozen=True)
class SacSettings:
    """The settings of a training run (mostly SB3's names); the defaults made the shipped
    policy (see the module doc for what they were chosen against)."""

    gamma: float = 0.95
    learning_rate: float = 1e-3
    buffer_size: int = 1_000_000
    learning_starts: int = 1_000
    batch_size: int = 256
    tau: float = 0.05
    n_sampled_goal: int = 4
    threshold: float = SETTLE_TOLERANCE
    """Success distance of the reward (m): the world's settling distance, 5 mm."""
    stop_speed: float | None = None
    """If set, success also needs the fingertip slower than this (m/s); see the module doc
    for why the shipped policy does without."""


DEFAULT_SETTINGS = SacSettings()


class ReachTrainingEnv(ReacherGoalEnv):
    """``ReacherGoalEnv`` as the policy sees it (``skills.reacher.encoding``), whose reward
    (and ``is_success``) also asks the fingertip to have stopped: 0 within ``threshold``
    and slower than ``stop_speed``, else -1.

    ``info["speed"]`` carries the fingertip's speed after each step, so that
    ``compute_reward`` works on HER's relabelled batches, whose infos are the stored ones.
    """

    def __init__(self, threshold: float = SETTLE_TOLERANCE, stop_speed: float | None = None,
                 **kwargs: Any) -> None:
        super().__init__(threshold=threshold, **kwargs)
        self.stop_speed = stop_speed
        self.observation_space = encoded_space(self.observation_space)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        return encode(obs), {"is_success": False, "speed": 0.0}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool,
                                                  dict[str, Any]]:
        for _ in range(SUBSTEPS):
            self.arm.step(action)
        self._t += 1
        state = self.arm.state()
        info: dict[str, Any] = {"speed": state.speed}
        obs = encode(observe(state, self.goal))
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        info["is_success"] = reward == 0.0
        return obs, reward, False, self._t >= self.max_steps, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """On encoded goals, single or batched (HER relabels whole batches)."""
        near = goal_distance(achieved_goal, desired_goal) < self.threshold
        if self.stop_speed is not None:
            near = near & (_speeds(info) < self.stop_speed)
        return -(~near).astype(np.float32)


def _speeds(info: Mapping[str, Any] | Iterable[Mapping[str, Any]]) -> np.ndarray:
    """The speeds of one info dict or of a batch of them (HER's)."""
    if isinstance(info, Mapping):
        return np.asarray(info["speed"], dtype=np.float64)
    return np.array([i["speed"] for i in info], dtype=np.float64)


def make_model(env: ReacherGoalEnv, seed: int = 0, settings: SacSettings = DEFAULT_SETTINGS
               ) -> SAC:
    """An untrained SAC + HER model on ``env`` with ``settings``."""
    from stable_baselines3 import SAC, HerReplayBuffer

    return silence(SAC(
        "MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": settings.n_sampled_goal,
                              "goal_selection_strategy": "future",
                              "copy_info_dict": settings.stop_speed is not None},
        learning_starts=settings.learning_starts, buffer_size=settings.buffer_size,
        batch_size=settings.batch_size, tau=settings.tau, gamma=settings.gamma,
        learning_rate=settings.learning_rate, policy_kwargs={"net_arch": list(NET_ARCH)},
        seed=seed, device="cpu", verbose=0))


def train_reacher_policy(steps: int = DEFAULT_STEPS, seed: int = 0, progress: bool = True,
                         threads: int | None = 1, settings: SacSettings = DEFAULT_SETTINGS,
                         callback: Any = None) -> SAC:
    """Train the reaching policy for ``steps`` env steps (control steps) and return it.

    ``threads`` sets torch's thread count for the run (None keeps the current one);
    ``callback`` is an SB3 callback run beside the progress bar. The model is not saved:
    measure it (``skills.reacher.evaluation`` with a ``ReacherPolicyController``) and save
    it with ``skills.reacher.policy_file.save_reacher_policy``, or use
    ``retrain_reacher_policy``, which does all three.
    """
    import torch

    steps = expect_int(steps, "train_reacher_policy: steps", 1)
    if threads is not None:
        torch.set_num_threads(threads)
    env = ReachTrainingEnv(threshold=settings.threshold, stop_speed=settings.stop_speed)
    try:
        model = make_model(env, seed, settings)
        bar = progress_callback(steps, "training reacher (SAC+HER)") if progress else None
        callbacks = [c for c in (callback, bar) if c is not None]
        model.learn(steps, callback=callbacks or None)
    finally:
        env.close()
    return model


@dataclass(frozen=True)
class TrainingReport:
    """A finished ``retrain_reacher_policy``: its run, its figures, where it was saved."""

    steps: int
    seed: int
    seconds: float
    reaches: ReachReport
    chains: ReachReport
    path: Path

    @property
    def passed(self) -> bool:
        """The benchmark's marks: single reaches at least 97%, chains of five at least 95%."""
        from skills.reacher.evaluation import CHAIN_MARK, REACH_MARK

        return self.reaches.rate >= REACH_MARK and self.chains.rate >= CHAIN_MARK


def retrain_reacher_policy(path: Path | str = DEFAULT_POLICY, steps: int = DEFAULT_STEPS,
                           seed: int = 0, overwrite: bool = False, progress: bool = True,
                           reach_count: int = 200, chain_count: int = 50,
                           settings: SacSettings = DEFAULT_SETTINGS) -> TrainingReport:
    """Train, measure (``reach_count`` single reaches and ``chain_count`` chains of five, as
    the benchmark does) and save to ``path`` with the figures recorded in the description.

    The target is checked before training (an existing file is kept unless ``overwrite``),
    and written only once training and measurement are done, atomically.
    """
    from skills.common.policy_files import check_target
    from skills.reacher.controllers import ReacherPolicyController
    from skills.reacher.evaluation import chain_trials, reach_trials
    from skills.reacher.policy_file import save_reacher_policy

    target = check_target(path, overwrite)
    start = time.perf_counter()
    model = train_reacher_policy(steps, seed, progress=progress, settings=settings)
    seconds = time.perf_counter() - start
    controller = ReacherPolicyController(model)
    reaches = reach_trials(reach_count, controller=controller)
    chains = chain_trials(chain_count, controller=controller)
    figures = {k: v for k, v in asdict(settings).items() if v is not None}
    save_reacher_policy(model, target, overwrite=overwrite, steps=steps, seed=seed,
                        train_seconds=round(seconds, 1), reach_rate=reaches.rate,
                        chain_rate=chains.rate, **figures)
    return TrainingReport(steps, seed, seconds, reaches, chains, target)
