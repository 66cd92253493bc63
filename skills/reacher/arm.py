"""The planar two-link arm of ``pybullet_data``'s ``mjcf/reacher.xml``, made controllable.

Both simulators with this arm in them (``ReacherGoalEnv``, where a reaching policy will be
trained, and ``ReacherWorld``, where skills run) take it from here, so a policy trained in
one moves the other's fingertip the same way: same damping, same torque limit, same
physics step. The kinematics (forward, Jacobian, the analytic inverse) are closed-form:
the arm is two links turning about parallel vertical axes, so nothing needs PyBullet's
numerical IK. This module imports nothing else from ``skills.reacher``.

Why damping is added (measured with ``python -m skills.reacher.arm``). PyBullet's MJCF
loader drops the file's ``armature="1"`` and ``damping="1"``, which in MuJoCo make each
joint a heavy, viscous rotor. What is left is an arm of 75 g whose mass matrix has
eigenvalues from 8.4e-5 kg m² (stretched out) to 1.6e-3 kg m²:

- without damping, a torque of 0.01 N m on the shoulder spins it up to 2.2 rad/s in
  0.1 s and 11.6 rad/s in 1 s, with no terminal speed, and an elbow let go at 5 rad/s
  still turns at 4.9 rad/s ten steps later; a controller sampling at 60 Hz can only brake
  it with derivative gains below 2·8.4e-5·60 ≈ 0.01 N m s/rad before its own delay makes
  it unstable, so every stop would be an overshoot;
- PyBullet applies ``jointDamping`` explicitly, once per physics step, as the torque
  ``-d·q̇``. Per step a velocity is scaled by ``1 - d·dt/λ`` for a mass-matrix eigenvalue
  λ, so the damping itself is stable only for ``d < 2·λmin/dt ≈ 0.040`` and decays
  without sign flips only for ``d < λmin/dt ≈ 0.020``. Measured: 0.05 flips the elbow's
  speed every step and runs away to PyBullet's 100 rad/s clamp within ten steps; 0.02
  removes 86% of it in the first step;
- ``JOINT_DAMPING = 0.01`` is half the monotone bound (worst per-step factor 0.50) and a
  quarter of the stability bound. It turns torque into a velocity command: 0.01 N m
  settles the shoulder at ``q̇ = τ/d`` = 1.0 rad/s, with a time constant of at most
  λmax/d = 0.16 s, so the arm comes to rest by itself about 0.5 s after the torque stops,
  which is what makes "the fingertip stopped at a ball" a state a controller (or a
  learned policy) can reach and hold.

One trap, found on the way: ``changeDynamics(..., maxJointVelocity=...)`` in the same
call as ``jointDamping`` silently drops the damping in PyBullet 3.2.7 (the arm then spins
up to 40 rad/s under 0.02 N m), so the speed clamp is left at PyBullet's default.

With ``TORQUE_LIMIT = 0.05`` N m the joints' terminal speed is 5 rad/s, the fingertip's
about 1 m/s: a reach across the workspace takes well under a second.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ltl2pddl.errors import EngineError
from skills.blocks.bullet import p, pybullet_data

L1 = 0.1
"""Upper link: shoulder to elbow (m), from ``reacher.xml``."""
L2 = 0.11
"""Forearm: elbow to the fingertip's centre (m); the link is 0.1 m, the fingertip 1 cm on."""
ELBOW_LIMIT = 3.0
"""The elbow's range is ±3 rad in ``reacher.xml``; the shoulder turns freely."""
REACH = L1 + L2
MIN_REACH = math.sqrt(L1**2 + L2**2 + 2 * L1 * L2 * math.cos(ELBOW_LIMIT))
"""Nearest the fingertip can come to the shoulder with the elbow at its limit (1.8 cm)."""
TIP_HEIGHT = 0.01
"""The arm's plane above the ground (``body0 pos``)."""

TIME_STEP = 1.0 / 240.0
"""PyBullet's default physics step, set explicitly: the damping bound above depends on it."""
JOINT_DAMPING = 0.01
"""N m s/rad on both joints; see the module docstring for the measurement behind it."""
TORQUE_LIMIT = 0.05
"""N m: the largest torque either joint is given (an action of ±1)."""
MAX_JOINT_SPEED = 100.0
"""rad/s: PyBullet's default clamp on joint speeds, stated so observations can be bounded."""

FLOOR_RGBA = (0.22, 0.24, 0.28, 1.0)

REACHER_XML = os.path.join(pybullet_data.getDataPath(), "mjcf", "reacher.xml")


@dataclass(frozen=True)
class ArmState:
    """Joint angles and speeds, and the fingertip's position and velocity in the plane.

    The shoulder angle ``q[0]`` is unbounded (the joint is continuous: after a few turns
    it may read 7 rad); the elbow's ``q[1]`` stays within ±``ELBOW_LIMIT``.
    """

    q: tuple[float, float]
    qd: tuple[float, float]
    tip: tuple[float, float]
    tip_velocity: tuple[float, float]

    @property
    def speed(self) -> float:
        return math.hypot(*self.tip_velocity)


def forward(q: tuple[float, float] | np.ndarray) -> tuple[float, float]:
    """The fingertip's (x, y) for joint angles ``q``."""
    a, b = float(q[0]), float(q[1])
    return (L1 * math.cos(a) + L2 * math.cos(a + b), L1 * math.sin(a) + L2 * math.sin(a + b))


def jacobian(q: tuple[float, float] | np.ndarray) -> np.ndarray:
    """d(tip)/d(q), 2x2: the fingertip's velocity is ``jacobian(q) @ qd``."""
    a, b = float(q[0]), float(q[1])
    s1, c1 = math.sin(a), math.cos(a)
    s12, c12 = math.sin(a + b), math.cos(a + b)
    return np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def wrap(angle: float) -> float:
    """``angle`` in [-pi, pi): the shoulder's error is measured the short way round."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def inverse(target: tuple[float, float] | np.ndarray,
            near: tuple[float, float] | np.ndarray | None = None) -> tuple[float, float] | None:
    """Joint angles putting the fingertip at ``target``, or None if it is out of reach.

    Two solutions exist (elbow bent either way); the one closer to ``near`` in joint
    space is returned, with the shoulder angle expressed as ``near[0]`` plus the short
    way round, so that a PD controller on the result never turns the long way. Without
    ``near`` the elbow bends positively and the shoulder lies in [-pi, pi).
    """
    x, y = float(target[0]), float(target[1])
    cos_b = (x * x + y * y - L1**2 - L2**2) / (2 * L1 * L2)
    if not -1.0 <= cos_b <= 1.0:
        return None
    best: tuple[float, float] | None = None
    best_distance = math.inf
    for b in (math.acos(cos_b), -math.acos(cos_b)):
        if abs(b) > ELBOW_LIMIT:
            continue
        a = math.atan2(y, x) - math.atan2(L2 * math.sin(b), L1 + L2 * math.cos(b))
        if near is None:
            return (wrap(a), b)
        a = float(near[0]) + wrap(a - float(near[0]))
        distance = abs(a - float(near[0])) + abs(b - float(near[1]))
        if distance < best_distance:
            best, best_distance = (a, b), distance
    return best


class ReacherArm:
    """The arm inside one physics client: its state, torques and physics steps.

    Loading the MJCF also creates its arena (ground, four low walls, the shoulder's
    post), which collide with nothing (``contype=0``) and are kept as scenery, and a target ball on
    two slide joints, which is removed: the worlds draw their own balls.
    """

    JOINTS = (0, 2)
    """PyBullet joint indices of ``joint0`` (shoulder) and ``joint1`` (elbow); the MJCF's
    fixed joints (1, 3, 4) sit between them."""
    TIP_LINK = 4

    def __init__(self, client: int) -> None:
        self.client = client
        self._p = {"physicsClientId": client}
        p.setTimeStep(TIME_STEP, **self._p)
        bodies = p.loadMJCF(REACHER_XML, **self._p)
        self.body = -1
        self.scenery: list[int] = []
        for body in bodies:
            names = {p.getJointInfo(body, j, **self._p)[1].decode()
                     for j in range(p.getNumJoints(body, **self._p))}
            if {"joint0", "joint1"} <= names:
                self.body = body
            elif "target_x" in names:
                p.removeBody(body, **self._p)
            else:
                self.scenery.append(body)
        if self.body < 0:
            raise EngineError(f"{REACHER_XML}: no body with joints joint0 and joint1")
        self._paint()
        for joint in self.JOINTS:
            # Not with ``maxJointVelocity`` in the same call: PyBullet 3.2.7 then silently
            # drops the damping (measured: the arm spins up to 40 rad/s under 0.02 N m).
            p.changeDynamics(self.body, joint, jointDamping=JOINT_DAMPING, linearDamping=0.0,
                             angularDamping=0.0, **self._p)
        # PyBullet gives every joint a velocity motor that acts as friction; torque
        # control needs it switched off.
        p.setJointMotorControlArray(self.body, list(self.JOINTS), p.VELOCITY_CONTROL,
                                    forces=[0.0, 0.0], **self._p)

    def _paint(self) -> None:
        """The file's colours (PyBullet's MJCF loader drops ``rgba``), on a dark floor
        without the default checker texture, so that every ball, white included, stands
        out from above."""
        for body in self.scenery:
            name = p.getBodyInfo(body, **self._p)[0].decode()
            rgba = FLOOR_RGBA if name == "ground" else (0.9, 0.4, 0.6, 1.0)
            p.changeVisualShape(body, -1, rgbaColor=rgba, textureUniqueId=-1, **self._p)
        for link in (1, 3):
            p.changeVisualShape(self.body, link, rgbaColor=(0.0, 0.4, 0.6, 1.0), **self._p)
        p.changeVisualShape(self.body, self.TIP_LINK, rgbaColor=(0.0, 0.8, 0.6, 1.0),
                            **self._p)

    def state(self) -> ArmState:
        """Read the joints; the fingertip follows by forward kinematics (exact here)."""
        a, b = p.getJointStates(self.body, list(self.JOINTS), **self._p)
        q = (float(a[0]), float(b[0]))
        qd = (float(a[1]), float(b[1]))
        v = jacobian(q) @ np.asarray(qd)
        return ArmState(q, qd, forward(q), (float(v[0]), float(v[1])))

    def set_joints(self, q: tuple[float, float], qd: tuple[float, float] = (0.0, 0.0)) -> None:
        """Teleport the joints (resets and tests); physics is not stepped."""
        for joint, angle, speed in zip(self.JOINTS, q, qd, strict=True):
            p.resetJointState(self.body, joint, float(angle), float(speed), **self._p)

    def step(self, action: np.ndarray | tuple[float, float]) -> None:
        """One physics step under torques ``action * TORQUE_LIMIT`` (``action`` clipped to
        [-1, 1]). PyBullet clears applied torques after each step, so they are set anew."""
        torques = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) * TORQUE_LIMIT
        p.setJointMotorControlArray(self.body, list(self.JOINTS), p.TORQUE_CONTROL,
                                    forces=[float(t) for t in torques], **self._p)
        p.stepSimulation(**self._p)


def _measure_damping() -> None:
    """Print the measurements quoted in the module docstring."""
    client = p.connect(p.DIRECT)
    try:
        arm = ReacherArm(client)
        eig = [np.linalg.eigvalsh(np.array(p.calculateMassMatrix(arm.body, [0.0, b],
                                                                 physicsClientId=client)))
               for b in np.linspace(-ELBOW_LIMIT, ELBOW_LIMIT, 61)]
        low, high = min(e[0] for e in eig), max(e[1] for e in eig)
        print(f"mass matrix eigenvalues {low:.2e} .. {high:.2e} kg m^2; "
              f"damping stable below {2 * low / TIME_STEP:.3f}, "
              f"monotone below {low / TIME_STEP:.3f} N m s/rad")
        for d in (0.0, 0.005, 0.01, 0.02, 0.05):
            for joint in arm.JOINTS:
                p.changeDynamics(arm.body, joint, jointDamping=d, physicsClientId=client)
            arm.set_joints((0.0, 0.0))
            speeds = []
            for _ in range(240):
                arm.step((0.01 / TORQUE_LIMIT, 0.0))
                speeds.append(arm.state().qd[0])
            arm.set_joints((0.0, 0.0), (0.0, 5.0))
            decay = []
            for _ in range(10):
                arm.step((0.0, 0.0))
                decay.append(arm.state().qd[1])
            print(f"d={d:<5}: 0.01 N m on the shoulder -> {speeds[23]:7.2f} rad/s after 0.1 s, "
                  f"{speeds[-1]:7.2f} after 1 s; elbow let go at 5 rad/s -> "
                  + " ".join(f"{v:.2f}" for v in decay[:4]) + f" ... {decay[-1]:.3g}")
    finally:
        p.disconnect(client)


if __name__ == "__main__":
    _measure_damping()
