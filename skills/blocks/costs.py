"""Edge costs for the planners from the reaching policy's critic.

A grounded operator's cost is what the policy's critic says its skill's hand motions
cost (``PolicyController.cost_to_go``, from the current poses), plus the discounted
cost of the scripted grasp or release's fixed time, in tenths (PDDL's action costs
are integers). So the planner prefers,
among plans of equal length, the one whose motions are short — picking from the near
tower, putting down on the near spot — which unit costs cannot tell apart.

Costs are a function of the poses at planning time; ``ltl2pddl.execution.follow`` asks for fresh
ones whenever it (re)plans.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.errors import UnknownName
from skills.blocks.controllers import PolicyController
from skills.blocks.pybullet_world import BLOCK, BulletBlocksWorld
from skills.blocks.reach import SUBSTEPS

SCALE = 10.0
"""Costs are tenths of the critic's unit, so rounding to integers keeps their order."""

SCRIPTED_ACTIONS = 60 / SUBSTEPS
"""The scripted close or open (60 physics steps), in policy actions of ``SUBSTEPS``."""


_Leg = tuple[np.ndarray, np.ndarray]
"""One hand motion the critic prices: from a start position to a goal position."""


def critic_costs(world: BulletBlocksWorld, controller: PolicyController
                 ) -> Callable[[GroundAction], float]:
    """Costs of every grounding in ``world``'s current configuration.

    All motions are priced in one batched critic call. Groundings whose precondition
    fails get the cost of the motion they would attempt: planners never choose them
    (the model says they change nothing), so any finite value will do.
    """
    priced = _price_legs(_grounding_legs(world), controller)

    def cost(action: GroundAction) -> float:
        try:
            return priced[action]
        except KeyError:
            raise UnknownName(f"no cost for {action}: not a grounding of this world") from None

    return cost


def _grounding_legs(world: BulletBlocksWorld) -> dict[GroundAction, list[_Leg]]:
    """The three hand motions each grounding's skill would make from the current poses."""
    names = world.names
    safe = world.safe_height()
    hand = world.ee_position()
    pos = {b: np.asarray(world.block_position(b), dtype=np.float32) for b in names}
    spot = world.free_spot() or (float(pos[names[0]][0]), float(pos[names[0]][1]))
    legs: dict[GroundAction, list[_Leg]] = {}
    for x in names:
        grasp = float(pos[x][2]) + 0.005
        legs[GroundAction("Pick", (x,))] = [
            (hand, _above(pos[x], safe)),
            (_above(pos[x], safe), _above(pos[x], grasp)),
            (_above(pos[x], grasp), _above(pos[x], safe)),
        ]
        for y in names:
            legs[GroundAction("Place", (x, y))] = _put_down(pos[x], pos[y],
                                                            float(pos[y][2]) + BLOCK, safe)
        legs[GroundAction("PutOnTable", (x,))] = _put_down(pos[x], spot, BLOCK / 2, safe)
    return legs


def _above(p: np.ndarray | tuple[float, ...], z: float) -> np.ndarray:
    return np.asarray((p[0], p[1], z), dtype=np.float32)


def _put_down(start: np.ndarray, xy: np.ndarray | tuple[float, ...], block_z: float,
              safe: float) -> list[_Leg]:
    """Carry from above ``start`` to above ``xy``, lower to ``block_z``, retreat
    (the motions of ``BulletBlocksWorld._put_down``)."""
    drop = block_z + 0.007
    return [(_above(start, safe), _above(xy, safe)), (_above(xy, safe), _above(xy, drop)),
            (_above(xy, drop), _above(xy, safe))]


def _price_legs(legs: dict[GroundAction, list[_Leg]], controller: PolicyController
                ) -> dict[GroundAction, float]:
    """Each grounding's motions by the critic, in one batch, plus its scripted grasp or
    release, in tenths."""
    order = list(legs)
    starts = np.stack([a for g in order for a, _ in legs[g]])
    goals = np.stack([b for g in order for _, b in legs[g]])
    motion = controller.cost_to_go(starts, goals).reshape(len(order), 3).sum(axis=1)
    gamma = float(controller.policy.gamma)
    scripted = (1 - gamma ** SCRIPTED_ACTIONS) / (1 - gamma)
    return {g: SCALE * (float(motion[i]) + scripted) for i, g in enumerate(order)}
