"""The Room domain seen through ``ltl2pddl.core.world.SymbolicWorld``.

This is the only place where the symbolic names (``FromTo``, ``r1``, ``red``) meet
the low-level env, so learners, planners and the CLI never need to know that rooms
are made of cells.
"""

from __future__ import annotations

from ltl2pddl.core.symbols import (
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.core.world import ExecutionResult, WorldBase
from ltl2pddl.errors import InputError
from skills.room.controllers import SkillResult, run_from_to
from skills.room.env import RoomEnv
from skills.room.layout import Cell, RoomLayout
from skills.room.snapshot import RoomSnapshot

ROOM_TYPE = "room"
COLOR_TYPE = "color"
FROM_TO = "FromTo"


def room_signature() -> Signature:
    """The Room vocabulary of the paper: six predicates and the single ``FromTo``."""
    return Signature(
        name="room",
        predicates=(
            Predicate("At", (ROOM_TYPE,)),
            Predicate("Visited", (ROOM_TYPE,)),
            Predicate("Connect", (ROOM_TYPE, ROOM_TYPE)),
            Predicate("Lock", (ROOM_TYPE, ROOM_TYPE, COLOR_TYPE)),
            Predicate("HasKey", (COLOR_TYPE,)),
            Predicate("RoomHasKey", (ROOM_TYPE, COLOR_TYPE)),
        ),
        operators=(OperatorSignature(FROM_TO, (("X", ROOM_TYPE), ("Y", ROOM_TYPE))),),
        type_parents=(("object", None), (ROOM_TYPE, "object"), (COLOR_TYPE, "object")),
    )


class RoomWorld(WorldBase):
    """A ``SymbolicWorld`` over a ``RoomEnv``: L(s) for states, controllers for actions.

    ``route`` accumulates the cells walked since ``reset`` (successful skills only,
    since failed ones are undone) so an episode can be drawn afterwards.
    """

    def __init__(self, layout: RoomLayout | None = None, render_mode: str | None = None) -> None:
        self.env = RoomEnv(layout, render_mode=render_mode)
        self.layout = self.env.layout
        signature = room_signature()
        objects = tuple(Object(r, ROOM_TYPE) for r in self.layout.room_names)
        objects += tuple(Object(c, COLOR_TYPE) for c in self.layout.colors)
        self._universe = Universe(signature, objects)
        self._all_actions = [
            GroundAction(FROM_TO, (x, y))
            for x in self.layout.room_names
            for y in self.layout.grid_neighbours(x)
        ]
        self.route: list[Cell] = [self.env.pos]
        self.last_result: SkillResult | None = None

    @property
    def universe(self) -> Universe:
        return self._universe

    @property
    def signature(self) -> Signature:
        return self._universe.signature

    def reset(self, seed: int | None = None) -> State:
        self.env.reset(seed=seed)
        self.route = [self.env.pos]
        self.last_result = None
        return self.labels()

    def labels(self) -> State:
        return self.env.labels()

    def get_snapshot(self) -> RoomSnapshot:
        """The env's low-level state, so a world can be drawn like its env."""
        return self.env.get_snapshot()

    def close(self) -> None:
        """Close the gymnasium env (by gymnasium's contract, closing twice is harmless)."""
        self.env.close()

    def local_actions(self) -> list[GroundAction]:
        """``FromTo(X, Y)`` towards every grid neighbour of the current room, walls too.

        Walls are kept so the data shows that ``FromTo`` needs ``Connect``.
        """
        here = self.env.room
        return [GroundAction(FROM_TO, (here, y)) for y in self.layout.grid_neighbours(here)]

    def all_actions(self) -> list[GroundAction]:
        return list(self._all_actions)

    def execute(self, action: GroundAction) -> ExecutionResult:
        """Run the controller for ``action``; unknown operators or rooms raise.

        Non-neighbouring room pairs (which a planner grounding every pair may ask
        for) simply fail, like any other impossible attempt.
        """
        if action.operator != FROM_TO or len(action.args) != 2:
            raise InputError(f"the Room world only executes FromTo(X,Y), got {action}")
        source, target = action.args
        result = run_from_to(self.env, source, target)
        self.last_result = result
        if result.success:
            self.route.extend(result.cells[1:])
        return ExecutionResult(self.labels(), result.success, float(result.steps))
