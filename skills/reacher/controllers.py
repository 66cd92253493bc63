"""How the Reacher's fingertip gets to a ball: the learned SAC + HER policy, or the
analytic IK + PD fallback.

A controller sees exactly what ``ReacherGoalEnv`` gives a policy (``observe``'s Dict) and
returns the env's action (two torques in [-1, 1]), so the world runs the learned policy
and the fallback through one loop (``ReacherWorld``). ``begin`` marks the start of a
reach; the learned policy ignores it.

The learned controller (``ReacherPolicyController``, ``"learned"``) is one goal-conditioned
policy for every ball, trained by ``skills.reacher.training`` and shipped as
``skills/reacher/data/reacher_sac.json`` + ``.pt`` (``skills.reacher.policy_file``). It acts
through a NumPy copy of the actor (one torch call per control step would cost more than
the physics), and its critic prices reaches for the planners (``cost_to_go``,
``skills.reacher.costs``).

The IK + PD controller solves the two-link inverse kinematics once per reach (choosing the
elbow solution nearer the current pose, the shoulder the short way round) and then runs
a PD law on the joint angles at 60 Hz. Its gains were chosen by a sweep over 100 random
(start, goal) pairs (``python -m skills.reacher.evaluation --gains``): mean control steps
until settled (5 mm, 1 cm/s), all 100 settled unless said:

| kp \\ kd |  0   | 0.05 | 0.1  | 0.2  | 0.4            |
|---------|------|------|------|------|----------------|
| 1       | 63.3 | 57.5 | 67.6 | 89.5 | 68/100 settle  |
| 4       | 57.5 | 50.1 | 44.4 | 41.9 | 59/100 settle  |
| 8       | 59.0 | 50.2 | 45.4 | 38.8 | 54/100 settle  |

``kd = 0.4`` (0.02 N m s/rad) is past what a 60 Hz loop can apply to the lightest mode of
the arm (2·8.4e-5 kg m² · 60 Hz ≈ 0.01 N m s/rad, ``skills.reacher.arm``): up to
half the reaches never settle;
``kd = 0.2`` sits right at that bound. ``kp = 4, kd = 0.1`` keeps a factor of two from
it and is within 15% of the fastest. The integral term is left out: nothing (no gravity
in the arm's plane, no friction) biases the joints, so PD converges exactly. The
measured success of reaches and chains is in ``skills.reacher.evaluation``.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ltl2pddl.errors import EngineError, InputError, UnknownName
from skills.reacher.arm import MIN_REACH, REACH, inverse, wrap
from skills.reacher.encoding import encode
from skills.reacher.env import joints_of

if TYPE_CHECKING:
    from stable_baselines3 import SAC

CONTROLLERS = ("learned", "ik")
"""Names ``make_controller`` accepts: the shipped SAC + HER policy, the IK + PD fallback."""


class ReacherController(Protocol):
    """Torque actions towards ``obs["desired_goal"]`` from ``ReacherGoalEnv`` observations."""

    name: str

    def begin(self, obs: dict[str, np.ndarray]) -> None:
        """A reach towards ``obs["desired_goal"]`` starts from the pose in ``obs``."""
        ...

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The action (two torques in [-1, 1]) for one control step."""
        ...


class IKPDController:
    """Analytic two-link IK for the goal, then PD on the joint angles (see module doc).

    A goal out of reach is pulled onto the reachable annulus first, so the arm goes as
    near as it can instead of standing still.
    """

    name = "ik"

    def __init__(self, kp: float = 4.0, kd: float = 0.1) -> None:
        self.kp = kp
        self.kd = kd
        self.target: tuple[float, float] | None = None
        self._goal: tuple[float, float] | None = None

    def begin(self, obs: dict[str, np.ndarray]) -> None:
        q, _ = joints_of(obs["observation"])
        gx, gy = (float(v) for v in obs["desired_goal"])
        self._goal = (gx, gy)
        r = math.hypot(gx, gy)
        inner, outer = MIN_REACH + 1e-3, REACH - 1e-4
        if r < inner or r > outer:
            scale = (inner if r < inner else outer) / max(r, 1e-9)
            gx, gy = (gx * scale, gy * scale) if r > 1e-9 else (inner, 0.0)
        self.target = inverse((gx, gy), near=q)

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        goal = (float(obs["desired_goal"][0]), float(obs["desired_goal"][1]))
        if self.target is None or goal != self._goal:
            self.begin(obs)
        if self.target is None:
            raise EngineError(f"no joint angles reach {goal} even after pulling it into reach")
        q, qd = joints_of(obs["observation"])
        error = np.array([wrap(self.target[0] - q[0]), self.target[1] - q[1]])
        action = self.kp * error - self.kd * np.asarray(qd)
        return np.clip(action, -1.0, 1.0).astype(np.float32)


_Layers = list[tuple[np.ndarray, np.ndarray] | None]
"""An ``nn.Sequential`` of Linear layers, as (weight.T, bias), and ReLUs, as None."""


def _numpy_mlp(modules: Any, what: str) -> _Layers:
    """A copy of ``modules`` (Linear and ReLU only, anything else is refused) in float64."""
    import torch

    layers: _Layers = []
    for m in modules:
        if isinstance(m, torch.nn.Linear):
            layers.append((m.weight.detach().cpu().numpy().T.astype(np.float64),
                           m.bias.detach().cpu().numpy().astype(np.float64)))
        elif isinstance(m, torch.nn.ReLU):
            layers.append(None)
        else:
            raise InputError(f"the Reacher policy's {what} must be Linear layers and ReLUs, "
                             f"got {m}")
    return layers


def _run(layers: _Layers, x: np.ndarray) -> np.ndarray:
    for layer in layers:
        x = np.maximum(x, 0.0) if layer is None else x @ layer[0] + layer[1]
    return x


class ReacherPolicyController:
    """The learned goal-conditioned SAC policy (deterministic: the mean action, squashed).

    It takes ``observe``'s Dicts, as every controller does, and encodes them for the network
    (``skills.reacher.encoding``). The NumPy copy of the actor gives the actions SB3's
    ``predict(encode(obs), deterministic=True)`` gives (``tests/test_reacher_policy.py``
    checks it), in a few microseconds instead of a torch call's fraction of a millisecond.
    """

    name = "learned"

    def __init__(self, model: SAC) -> None:
        from stable_baselines3.common.torch_layers import CombinedExtractor

        policy = model.policy
        for part in (policy.actor, policy.critic):
            if not isinstance(part.features_extractor, CombinedExtractor):
                raise InputError("the Reacher policy must read its Dict observation with SB3's "
                                 f"CombinedExtractor, got {part.features_extractor}")
        self.model = model
        self.gamma = float(model.gamma)
        self.keys = tuple(model.observation_space.spaces)  # type: ignore[attr-defined]
        """The order CombinedExtractor concatenates the observation's parts in."""
        self._actor = _numpy_mlp(policy.actor.latent_pi, "actor") + _numpy_mlp(
            [policy.actor.mu], "actor")
        self._critics = [_numpy_mlp(q, "critic") for q in policy.critic.q_networks]

    def __repr__(self) -> str:
        return f"ReacherPolicyController(gamma={self.gamma})"

    @classmethod
    def load(cls, path: Path | str | None = None) -> ReacherPolicyController:
        """The shipped policy, or the one described at ``path``, loaded without unpickling."""
        from skills.reacher.policy_file import load_reacher_policy

        model, _ = load_reacher_policy(path)
        return cls(model)

    def _features(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        """The network's input: ``obs`` encoded, its parts flattened in the extractor's
        order."""
        encoded = encode(obs)
        return np.concatenate([encoded[k].reshape(
            -1, int(np.prod(self.model.observation_space[k].shape)))  # type: ignore[index]
            for k in self.keys], axis=1).astype(np.float64)

    def actions(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        """Deterministic actions for a batch of ``observe`` Dicts (each part of shape
        (n, d)); they are encoded (``skills.reacher.encoding``) on the way in."""
        return np.tanh(_run(self._actor, self._features(obs)))

    def begin(self, obs: dict[str, np.ndarray]) -> None:
        """Nothing to prepare: the policy reads the goal from every observation."""

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.actions(obs)[0].astype(np.float32)

    def cost_to_go(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        """The critic's discounted cost of each reach: -Q(s, pi(s), g), for a batch.

        With reward -1 per control step until the fingertip is stopped at the goal
        (``skills.reacher.training``), this is (1 - gamma^T) / (1 - gamma) for a reach of
        T steps: it orders reaches by their length, and is clipped to [0, 1 / (1 - gamma)].
        It is not inverted into T: SAC's soft Q carries the entropy bonus. The mean of the
        twin critics is used; their minimum is a pessimistic training target, not an
        estimate.
        """
        features = self._features(obs)
        x = np.concatenate([features, self.actions(obs)], axis=1)
        q = np.mean([_run(layers, x)[:, 0] for layers in self._critics], axis=0)
        return np.clip(-q, 0.0, 1.0 / (1.0 - self.gamma))


_SHARED: dict[tuple[str, int, int], ReacherPolicyController] = {}
_SHARED_LOCK = threading.Lock()


def shared_policy_controller(path: Path | str | None = None) -> ReacherPolicyController:
    """The controller described at ``path`` (None: the shipped one), loaded once per process
    and file version: it holds no state between reaches, so every world of a collection or
    a benchmark can share it. A file changed since (size or mtime) is loaded again."""
    from skills.reacher.policy_file import description_path

    source = description_path(path)
    stat = source.stat()
    key = (str(source.resolve()), stat.st_mtime_ns, stat.st_size)
    with _SHARED_LOCK:
        if key not in _SHARED:
            _SHARED[key] = ReacherPolicyController.load(source)
        return _SHARED[key]


def make_controller(name: str, policy: Path | str | None = None) -> ReacherController:
    """``"learned"`` (the shipped policy, or the one described at ``policy``) or ``"ik"``
    (the analytic IK + PD controller); anything else is refused."""
    if name == "ik":
        if policy is not None:
            raise InputError("a policy file is for the learned controller, not for 'ik'")
        return IKPDController()
    if name == "learned":
        return shared_policy_controller(policy)
    raise UnknownName(f"unknown reacher controller {name!r}; choose one of "
                      f"{', '.join(CONTROLLERS)}")
