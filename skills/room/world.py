"""The Room domain seen through ``ltl2pddl.core.world.SymbolicWorld``.

This is the only place where the symbolic names (``FromTo``, ``r1``, ``red``) meet
the low-level env, so learners, planners and the CLI never need to know that rooms
are made of cells.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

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
from ltl2pddl.errors import ArgumentTypeError, InputError, UnknownName
from skills.room.controllers import SkillResult, run_from_to
from skills.room.env import RoomEnv
from skills.room.layout import Cell, RoomLayout
from skills.room.local_view import check_room_size
from skills.room.snapshot import RoomSnapshot

ROOM_TYPE = "room"
COLOR_TYPE = "color"
FROM_TO = "FromTo"

RoomController = Callable[[RoomEnv, str, str], SkillResult]
"""Executes ``FromTo(X, Y)`` in the env: ``run_from_to`` or a ``LearnedRoomController``."""

CONTROLLERS = ("learned", "bfs")
"""The controllers by name: the DQN policy (the default, as the paper) and the
shortest-path reference."""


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

    ``controller`` is ``"learned"`` (the DQN policy at ``policy``, the shipped one by
    default; loaded at the first ``FromTo`` and shared by the worlds of a process, so a
    world that only labels states never loads torch), ``"bfs"`` (shortest paths, the
    reference) or any ``RoomController``. ``route`` accumulates the cells walked since
    ``reset`` (successful skills only, since failed ones are undone) so an episode can be
    drawn afterwards.
    """

    def __init__(self, layout: RoomLayout | None = None, render_mode: str | None = None,
                 controller: str | RoomController = "learned",
                 policy: Path | str | None = None) -> None:
        self._controller = _controller(controller, policy)
        self._policy = policy
        self.env = RoomEnv(layout, render_mode=render_mode)
        self.layout = self.env.layout
        if self._controller is None:  # refused now, not at the first FromTo
            check_room_size(self.layout.room_size)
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
        self._local: dict[str, list[GroundAction]] = {}

    @property
    def controller(self) -> RoomController:
        """The controller executing ``FromTo`` (the learned one is loaded here, once)."""
        if self._controller is None:
            from skills.room.learned import shared_controller

            self._controller = shared_controller(self._policy)
        return self._controller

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
        actions = self._local.get(here)
        if actions is None:  # built once per room: labels and learners ask at every step
            actions = self._local[here] = [GroundAction(FROM_TO, (here, y))
                                           for y in self.layout.grid_neighbours(here)]
        return list(actions)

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
        result = self.controller(self.env, source, target)
        self.last_result = result
        if result.success:
            self.route.extend(result.cells[1:])
            return ExecutionResult(self.labels(), True, float(result.steps))
        return ExecutionResult(self.labels(), False, float(result.steps),
                               disturbed=self._passable(source, target))

    def _passable(self, source: str, target: str) -> bool:
        """Whether the shortest-path controller would have gone through where this one
        failed: then the learned controller slipped (it can dither until its step limit in
        a corner of a large room), and the world says so, since the rule was not wrong."""
        if self.controller is run_from_to:
            return False
        snapshot = self.env.get_snapshot()
        try:
            return run_from_to(self.env, source, target).success
        finally:
            self.env.set_snapshot(snapshot)


def _controller(controller: str | RoomController, policy: Path | str | None
                ) -> RoomController | None:
    """The controller ``controller`` names (None: the learned one, loaded when first used)."""
    if isinstance(controller, str):
        if controller not in CONTROLLERS:
            raise UnknownName(f"unknown Room controller {controller!r}; known: "
                              f"{', '.join(CONTROLLERS)}")
        if policy is not None and controller != "learned":
            raise InputError(f"a policy file is for the learned controller, not {controller!r}")
        if controller == "learned" and policy is not None:  # a bad file is named now
            from skills.room.policy_file import check_policy_file

            check_policy_file(policy)
        return None if controller == "learned" else run_from_to
    if not callable(controller):
        raise ArgumentTypeError(f"RoomWorld: controller must be one of {', '.join(CONTROLLERS)} "
                                f"or a function (env, source, target) -> SkillResult, got "
                                f"{type(controller).__name__}")
    if policy is not None:
        raise InputError("a policy file is for the learned controller, not a given function")
    return controller
