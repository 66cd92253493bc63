"""Edge costs for the planners from the reaching policy's critic.

A grounded operator's cost is what the policy's critic says its skill's hand motions
cost (``PolicyController.cost_to_go``, from the current poses), plus the discounted
cost of the scripted grasp or release's fixed time, in tenths (PDDL's action costs
are integers). So the planner prefers,
among plans of equal length, the one whose motions are short — picking from the near
tower, putting down on the near spot — which unit costs cannot tell apart.

Costs are a function of the poses at planning time; ``ltl2pddl.follow`` asks for fresh
ones whenever it (re)plans.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ltl2pddl.symbolic import GroundAction
from skills.blocks.controllers import PolicyController
from skills.blocks.pybullet_world import BLOCK, BulletBlocksWorld
from skills.blocks.reach import SUBSTEPS

SCALE = 10.0
"""Costs are tenths of the critic's unit, so rounding to integers keeps their order."""

SCRIPTED_ACTIONS = 60 / SUBSTEPS
"""The scripted close or open (60 physics steps), in policy actions of ``SUBSTEPS``."""


def critic_costs(world: BulletBlocksWorld, controller: PolicyController
                 ) -> Callable[[GroundAction], float]:
    """Costs of every grounding in ``world``'s current configuration.

    All motions are priced in one batched critic call. Groundings whose precondition
    fails get the cost of the motion they would attempt: planners never choose them
    (the model says they change nothing), so any finite value will do.
    """
    names = world.names
    safe = world.safe_height()
    hand = world.ee_position()
    pos = {b: np.asarray(world.block_position(b), dtype=np.float32) for b in names}
    spot = world.free_spot()
    table = np.asarray((*spot, BLOCK / 2) if spot else (*pos[names[0]][:2], BLOCK / 2),
                       dtype=np.float32)

    def above(p: np.ndarray, z: float) -> np.ndarray:
        return np.asarray((p[0], p[1], z), dtype=np.float32)

    legs: dict[GroundAction, list[tuple[np.ndarray, np.ndarray]]] = {}
    for x in names:
        grasp = pos[x][2] + 0.005
        legs[GroundAction("Pick", (x,))] = [
            (hand, above(pos[x], safe)),
            (above(pos[x], safe), above(pos[x], grasp)),
            (above(pos[x], grasp), above(pos[x], safe)),
        ]
        for target, key in [(pos[y], GroundAction("Place", (x, y))) for y in names] \
                + [(table - np.asarray((0, 0, BLOCK), dtype=np.float32),
                    GroundAction("PutOnTable", (x,)))]:
            drop = target[2] + BLOCK + 0.007
            legs[key] = [
                (above(pos[x], safe), above(target, safe)),
                (above(target, safe), above(target, drop)),
                (above(target, drop), above(target, safe)),
            ]
    order = list(legs)
    starts = np.stack([a for g in order for a, _ in legs[g]])
    goals = np.stack([b for g in order for _, b in legs[g]])
    motion = controller.cost_to_go(starts, goals).reshape(len(order), 3).sum(axis=1)
    gamma = float(controller.policy.gamma)
    scripted = (1 - gamma ** SCRIPTED_ACTIONS) / (1 - gamma)
    priced = {g: SCALE * (float(motion[i]) + scripted) for i, g in enumerate(order)}

    def cost(action: GroundAction) -> float:
        try:
            return priced[action]
        except KeyError:
            raise KeyError(f"no cost for {action}: not a grounding of this world") from None

    return cost
