"""The Franka Panda as the blocks skills drive it: joints, limits, IK and position control.

Both simulators with a Panda in them (``PandaReachEnv``, where the reaching policy is
trained, and ``BulletBlocksWorld``, where it is used) take their arm from here, so a
policy trained in one moves the other's hand the same way: same IK (gripper pointing
down, near ``HOME``), same motor forces. ``Arm`` is what a controller may do with
either of them. This module imports nothing else from ``skills.blocks``.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from skills.blocks.bullet import p

EE_LINK = 11
"""The hand's grasp frame (``panda_grasptarget``, between the fingertips)."""
ARM_JOINTS = tuple(range(7))
FINGERS = (9, 10)
HOME = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, -math.pi / 4)
DOWN = p.getQuaternionFromEuler((math.pi, 0.0, math.pi / 2))
"""Gripper pointing down, yawed so the 21 cm long hand lies along x (radially) and
only its 7 cm width faces the neighbouring towers at the closer y spacing."""
LOWER = (-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671)
UPPER = (2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671)
ARM_FORCE = 240.0
"""Motor force (N m) of every arm joint under position control."""


class Arm(Protocol):
    """What a controller may do with a Panda: read the hand, solve IK, command, simulate."""

    def ee_position(self) -> np.ndarray: ...

    def ik(self, target: tuple[float, float, float] | np.ndarray) -> list[float]: ...

    def command_arm(self, q: list[float]) -> None: ...

    def simulate(self, steps: int) -> None: ...


def load_panda(client: int) -> int:
    """Load the Panda, fixed at the origin, into ``client``; its body id."""
    return int(p.loadURDF("franka_panda/panda.urdf", (0, 0, 0), useFixedBase=True,
                          physicsClientId=client))


def arm_ik(client: int, robot: int, target: tuple[float, float, float] | np.ndarray
           ) -> list[float]:
    """Arm joints putting the hand at ``target`` pointing down (``DOWN``), near ``HOME``."""
    q = p.calculateInverseKinematics(
        robot, EE_LINK, [float(v) for v in target], DOWN, lowerLimits=list(LOWER),
        upperLimits=list(UPPER), jointRanges=[u - lo for lo, u in zip(LOWER, UPPER,
                                                                      strict=True)],
        restPoses=list(HOME), maxNumIterations=60, residualThreshold=1e-4,
        physicsClientId=client)
    return list(q[:7])


def ee_position(client: int, robot: int) -> np.ndarray:
    """The hand's grasp point (between the fingertips), from forward kinematics."""
    state = p.getLinkState(robot, EE_LINK, computeForwardKinematics=True,
                           physicsClientId=client)
    return np.asarray(state[4], dtype=np.float32)


def command_arm(client: int, robot: int, q: tuple[float, ...] | list[float]) -> None:
    """Position targets ``q`` (the first seven values) for the arm joints."""
    p.setJointMotorControlArray(robot, list(ARM_JOINTS), p.POSITION_CONTROL,
                                targetPositions=list(q)[:7], forces=[ARM_FORCE] * 7,
                                physicsClientId=client)
