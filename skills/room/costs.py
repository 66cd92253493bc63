"""Edge costs for the planners from the learned Room controller's Q-values.

A grounded ``FromTo(X, Y)`` costs the steps the policy expects to walk
(``LearnedRoomController.expected_steps``), in tenths of a step (PDDL's action costs are
integers, and tenths keep the order of close figures). So among plans of equal length the
planner prefers the one whose rooms are quick to cross: doors in line rather than at
right angles, no key lying far from the way out. Unit costs cannot tell those apart.

Costs must be static per grounding, but the steps of ``FromTo(X, Y)`` depend on where
the agent enters X. From the room the agent is in they are priced from where it stands;
elsewhere, as the mean over the cells where a ``FromTo`` into X ends (the doorsteps
behind X's doors), except the door to Y itself: a plan crosses X on its way to Y, and
counting the one-step return through the door it came in by would make every room look
cheaper to cross than it is (on the counter-example's 8-operator plan the mean over all
doors priced 36 steps for 50 walked; without the return, 45). A room whose only door
leads to Y is priced from that door.

Locks are priced as if open: whether a lock can be passed is the learned model's business
(its preconditions ask for the key), and pricing a closed lock at the step limit would
only make the planner shun the door it fetches the key for. Keys lying in X are priced
where they lie now, so the detour to collect them counts.

Costs depend on the state at planning time; ``ltl2pddl.execution.follow`` asks for fresh
ones whenever it (re)plans.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.errors import UnknownName
from skills.room.learned import LearnedRoomController, arrival_cell
from skills.room.local_view import step_limit
from skills.room.snapshot import RoomSnapshot
from skills.room.world import FROM_TO, RoomWorld

SCALE = 10.0
"""Costs are tenths of a step, so rounding to integers keeps their order."""


def learned_costs(world: RoomWorld, controller: LearnedRoomController
                  ) -> Callable[[GroundAction], float]:
    """Costs of every ``FromTo`` grounding of ``world`` in its current state (see the module
    doc), from one batched network call. Pairs that are not grid neighbours, or are
    separated by a wall, get the step limit: their precondition fails, so planners never
    choose them, and any finite value will do."""
    layout = world.layout
    now = world.get_snapshot()
    passable = dataclasses.replace(now, opened=frozenset(layout.lock_map))
    limit = float(step_limit(layout.room_size))
    queries: list[tuple[RoomSnapshot, str]] = []
    owners: list[tuple[str, str]] = []
    for x in layout.room_names:
        doors = [y for y in layout.grid_neighbours(x) if frozenset((x, y)) not in layout.walls]
        for y in doors:
            entries = [z for z in doors if z != y] or [y]
            starts = ([now.pos] if x == now.room else
                      [arrival_cell(layout, z, x) for z in entries])
            for start in starts:
                queries.append((dataclasses.replace(passable, pos=start, room=x), y))
                owners.append((x, y))
    steps = controller.expected_steps(layout, queries)
    totals: dict[tuple[str, str], list[float]] = {}
    for pair, value in zip(owners, steps, strict=True):
        totals.setdefault(pair, []).append(float(value))
    priced = {pair: SCALE * sum(values) / len(values) for pair, values in totals.items()}
    rooms = frozenset(layout.room_names)

    def cost(action: GroundAction) -> float:
        if action.operator != FROM_TO or len(action.args) != 2 or not rooms.issuperset(
                action.args):
            raise UnknownName(f"no cost for {action}: not a FromTo grounding of this world")
        return priced.get((action.args[0], action.args[1]), SCALE * limit)

    return cost
