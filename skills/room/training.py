"""Training the learned Room controller: DQN with a 32 x 32 MLP, as the paper.

One network is trained for all four directions (the direction is given by the frame,
``skills.room.local_view``) on ``RoomExitEnv``'s random rooms of every supported size.

The discount is 0.9, not the usual 0.99. With a reward of 1 on success, one step more
costs a factor gamma, so the best action's Q-value beats bumping into a wall (which
stays put and costs a step) by a factor 1/gamma^2: 23% at 0.9 but 2% at 0.99, which is
within the approximation error of a network this small, and the greedy walk then bumps
into walls until the step limit. On the simplest rooms (5 x 5, no keys, always east)
these settings left 0% of the rooms after 50k steps at 0.99, and 100% after 20k at 0.9.
The step counts recovered from Q (``skills.room.learned``) gain as well: a relative
error e of Q is an error of e / |log gamma| steps, ten times less at 0.9.

The other settings were chosen on this task: 8 envs stepped together (one batched
forward pass for all), two gradient steps per 8 transitions, a learning rate falling
from 1e-3 to 1e-4 so that training ends on a settled network, and epsilon-greedy
exploration over the first 30% of the run.

A run is reproducible for a given seed and number of torch threads (more threads may
sum in another order).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ltl2pddl.errors import InputError
from skills.common.progress import progress_callback
from skills.common.sb3_logger import silence
from skills.room.exit_env import RoomExitEnv

if TYPE_CHECKING:
    from stable_baselines3 import DQN

NET_ARCH = (32, 32)
DEFAULT_STEPS = 600_000
"""Env steps of the shipped policy's training (see the README for the time it takes)."""


@dataclass(frozen=True)
class DqnSettings:
    """The settings of a training run (mostly SB3's names); the defaults made the shipped
    policy."""

    gamma: float = 0.9
    learning_rate: float = 1e-3
    final_learning_rate: float = 1e-4
    buffer_size: int = 100_000
    learning_starts: int = 5_000
    batch_size: int = 128
    n_envs: int = 8
    train_freq: int = 1
    gradient_steps: int = 2
    target_update_interval: int = 1_000
    exploration_fraction: float = 0.3
    exploration_final_eps: float = 0.05
    blocked: float = 0.1
    """The share of training rooms whose target side is a wall or a closed lock."""


def train_room_controller(steps: int = DEFAULT_STEPS, seed: int = 0, progress: bool = True,
                          threads: int | None = 1,
                          settings: DqnSettings = DqnSettings(),
                          callback: Any = None) -> DQN:
    """Train the controller's DQN for ``steps`` env steps and return the model.

    ``threads`` sets torch's thread count for the run (None keeps the current one). One
    is the fastest: the network is so small that a second thread only waits for the first,
    and on a busy machine two ran 5 to 10 times slower;
    ``callback`` is an SB3 callback run beside the progress bar. The model is not saved:
    evaluate it (``skills.room.evaluation.evaluate_controller`` with a
    ``LearnedRoomController``) and save it with ``skills.room.policy_file.save_room_policy``.
    """
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.env_util import make_vec_env

    if steps < 1:
        raise InputError(f"steps must be at least 1, got {steps}")
    if threads is not None:
        torch.set_num_threads(threads)
    env = make_vec_env(RoomExitEnv, n_envs=settings.n_envs, seed=seed,
                       env_kwargs={"blocked": settings.blocked})
    model = silence(DQN(
        "MlpPolicy", env, gamma=settings.gamma, seed=seed, device="cpu", verbose=0,
        policy_kwargs={"net_arch": list(NET_ARCH), "optimizer_kwargs": {"foreach": True}},
        learning_rate=_linear(settings.learning_rate, settings.final_learning_rate),
        buffer_size=settings.buffer_size, learning_starts=settings.learning_starts,
        batch_size=settings.batch_size, train_freq=settings.train_freq,
        gradient_steps=settings.gradient_steps,
        target_update_interval=settings.target_update_interval,
        exploration_fraction=settings.exploration_fraction,
        exploration_final_eps=settings.exploration_final_eps,
    ))
    bar = progress_callback(steps, "training room controller (DQN)") if progress else None
    callbacks = [c for c in (callback, bar) if c is not None]
    model.learn(steps, callback=callbacks or None)
    env.close()
    return model


def _linear(start: float, end: float) -> Callable[[float], float]:
    """SB3's learning-rate schedule: ``progress`` runs from 1 (start) to 0 (end)."""
    def rate(progress: float) -> float:
        return end + (start - end) * progress

    return rate
