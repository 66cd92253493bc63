"""Edge costs for the planners from the Reacher policy's critic.

A grounded ``GoToX()`` costs what the critic says the reach to ball X costs from the arm's
current state (pose and speeds): ``ReacherPolicyController.cost_to_go``, the discounted
number of control steps until the fingertip is stopped at X, in tenths (PDDL's action
costs are integers, and tenths keep the order of close figures). So among plans of equal
length the planner prefers the one that visits near balls, which unit costs cannot tell
apart. This is the blocks critic's route (``skills.blocks.costs``): static PDDL cost
functions, asked for afresh at every (re)plan by ``ltl2pddl.execution.follow``.

Costs must be static per grounding, so every ``GoTo`` is priced from where the fingertip
is at planning time, including those a plan takes after another visit. The ball the
fingertip is at is priced as a reach that never arrives (the critic's horizon): the
operator fails there without moving, so a plan gains nothing by it. Every other reach
costs at least one control step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.errors import UnknownName
from skills.reacher.controllers import ReacherPolicyController
from skills.reacher.env import observe
from skills.reacher.layout import COLOURS
from skills.reacher.symbols import goto
from skills.reacher.world import ReacherWorld

SCALE = 10.0
"""Costs are tenths of the critic's unit (a control step), so rounding to integers keeps
their order."""


def reach_costs(world: ReacherWorld, controller: ReacherPolicyController) -> dict[str, float]:
    """The critic's cost of reaching each ball from the arm's current state, in control
    steps (discounted), in one batched call; the ball the fingertip is at gets the horizon."""
    state = world.arm.state()
    views = [observe(state, world.layout.position(c)) for c in COLOURS]
    batch = {k: np.stack([v[k] for v in views]) for k in views[0]}
    values = controller.cost_to_go(batch)
    horizon = 1.0 / (1.0 - controller.gamma)
    return {c: horizon if c == world.at else max(1.0, float(v))
            for c, v in zip(COLOURS, values, strict=True)}


def critic_costs(world: ReacherWorld, controller: ReacherPolicyController
                 ) -> Callable[[GroundAction], float]:
    """Costs of every ``GoTo`` grounding in ``world``'s current state, in tenths of a
    control step: non-negative and finite (see the module doc)."""
    priced = {goto(c): SCALE * v for c, v in reach_costs(world, controller).items()}

    def cost(action: GroundAction) -> float:
        try:
            return priced[action]
        except (KeyError, TypeError):
            raise UnknownName(f"no cost for {action}: not a GoTo grounding of the Reacher"
                              ) from None

    return cost
