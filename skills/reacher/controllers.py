"""How the Reacher's fingertip gets to a ball: the analytic IK + PD fallback.

A controller sees exactly what ``ReacherGoalEnv`` gives a policy (``observe``'s Dict) and
returns the env's action (two torques in [-1, 1]), so the world can run the fallback and,
later, a learned SAC + HER policy through one loop (``ReacherWorld``). ``begin`` marks the
start of a reach; a learned policy can ignore it.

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
from typing import Protocol

import numpy as np

from ltl2pddl.errors import EngineError, UnknownName
from skills.reacher.arm import MIN_REACH, REACH, inverse, wrap
from skills.reacher.env import joints_of

CONTROLLERS = ("ik",)
"""Names ``make_controller`` accepts; the learned policy is the next step."""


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


def make_controller(name: str) -> ReacherController:
    """``"ik"`` (the analytic IK + PD controller); anything else is refused."""
    if name == "ik":
        return IKPDController()
    raise UnknownName(f"unknown reacher controller {name!r}; choose one of "
                      f"{', '.join(CONTROLLERS)}")
