"""How a blocks skill moves the hand: the scripted IK line or the learned SAC+HER policy.

A skill (Pick, Place, PutOnTable) is a fixed sequence of hand targets computed from the
objects' poses, with a scripted grasp (close the fingers, attach) and release (open,
detach) between them. Only the motion between targets differs between the two
controllers, so a controller is one method, ``move_to``; the world does the rest. That
keeps the two measured on exactly the same task (``examples/bench_skills.py``).

The learned controller follows the paper: a goal-conditioned policy whose goal is the
next target. Its critic also prices motions (``cost_to_go``), which gives the planners
an edge cost per grounded operator (``skills.blocks.costs``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ltl2pddl.errors import UnknownName
from skills.blocks.arm import Arm
from skills.blocks.reach import THRESHOLD, load_reach_policy, reach

if TYPE_CHECKING:
    from stable_baselines3 import SAC

CONTROLLERS = ("learned", "ik")
"""Names accepted by ``make_controller`` (and the command line's ``--controller``)."""


class Controller(Protocol):
    """How the hand gets from one skill target to the next (``make_controller`` names them)."""

    name: str

    def move_to(self, arm: Arm, target: tuple[float, float, float], fine: bool = False) -> bool:
        """Bring the hand to ``target``; ``fine`` marks the short last approach of a grasp or
        a release, which must end close to the target. True if it got there."""
        ...


class IKController:
    """Straight Cartesian lines: IK per waypoint, position control, then settle.

    Interpolating keeps the hand (and a held block) clear of other towers, which a
    single joint-space move would sweep through.
    """

    name = "ik"

    def __init__(self, tolerance: float = 0.004) -> None:
        self.tolerance = tolerance

    def move_to(self, arm: Arm, target: tuple[float, float, float], fine: bool = False) -> bool:
        segments, substeps, settle = (10, 4, 120) if fine else (15, 4, 120)
        start = arm.ee_position()
        goal = np.asarray(target, dtype=np.float64)
        for i in range(1, segments + 1):
            way = start + (goal - start) * i / segments
            arm.command_arm(arm.ik(way))
            arm.simulate(substeps)
        for _ in range(settle // 10):
            if np.linalg.norm(arm.ee_position() - goal) < self.tolerance:
                return True
            arm.command_arm(arm.ik(goal))
            arm.simulate(10)
        return bool(np.linalg.norm(arm.ee_position() - goal) < self.tolerance)


class PolicyController:
    """The learned reaching policy, given sub-goals along the line to the target.

    The policy alone would take any path it likes; sub-goals every ``leg`` metres keep
    the hand near the straight line, as the scripted skills assume (it must not sweep
    through a neighbouring tower). Intermediate sub-goals are passed at a looser
    ``via_tolerance`` so the hand does not stop at each; the last one must be within
    the policy's own threshold.
    """

    name = "learned"

    def __init__(self, policy: SAC, leg: float = 0.05, via_tolerance: float = 0.02,
                 max_actions: int = 40) -> None:
        self.policy = policy
        self.leg = leg
        self.via_tolerance = via_tolerance
        self.tolerance = THRESHOLD
        self.max_actions = max_actions

    @classmethod
    def load(cls, path: Path | str | None = None, trust: bool = False) -> PolicyController:
        """The shipped (or given) policy, loaded without unpickling (an SB3 zip only if
        ``trust``: see ``load_reach_policy``). Torch runs it on one thread: a 3-input MLP
        gains nothing from more, and parallel collection runs one world per core."""
        import torch

        torch.set_num_threads(1)
        return cls(load_reach_policy(path, trust=trust))

    def move_to(self, arm: Arm, target: tuple[float, float, float], fine: bool = False) -> bool:
        start = arm.ee_position()
        goal = np.asarray(target, dtype=np.float32)
        legs = max(1, math.ceil(float(np.linalg.norm(goal - start)) / self.leg))
        reached = False
        for i in range(1, legs + 1):
            way = start + (goal - start) * i / legs
            tol = self.tolerance if i == legs else self.via_tolerance
            reached = reach(arm, way, self.policy, self.max_actions, tol)
        return reached

    def cost_to_go(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """The critic's discounted cost of reaching each goal from each start: -Q(s, pi(s), g).

        With reward -1 per step until success this is (1 - gamma^T) / (1 - gamma) for a
        reach of T steps: it orders motions by length and is bounded by 1 / (1 - gamma).
        It is not inverted into T: SAC's soft Q carries the entropy bonus, which biases
        such an inversion upwards, the more so the longer the reach. The mean of the twin
        critics is used, as their minimum is a pessimistic target for training rather
        than an estimate.
        """
        import torch

        model = self.policy
        starts = np.asarray(starts, dtype=np.float32).reshape(-1, 3)
        goals = np.asarray(goals, dtype=np.float32).reshape(-1, 3)
        obs: dict[str, Any] = {"observation": starts, "achieved_goal": starts,
                               "desired_goal": goals}
        with torch.no_grad():
            tensors, _ = model.policy.obs_to_tensor(obs)
            actions = model.policy.actor(tensors, deterministic=True)
            q = torch.cat(model.policy.critic(tensors, actions), dim=1).mean(dim=1)
        horizon = 1.0 / (1.0 - float(model.gamma))
        return np.clip(-q.cpu().numpy().astype(np.float64), 0.0, horizon)


def make_controller(name: str, policy_path: Path | str | None = None) -> Controller:
    """``"learned"`` (the shipped or given policy) or ``"ik"``; anything else is refused."""
    if name == "ik":
        return IKController()
    if name == "learned":
        return PolicyController.load(policy_path)
    raise UnknownName(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
