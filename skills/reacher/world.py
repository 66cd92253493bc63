"""The paper's Reacher domain in PyBullet: a planar two-link arm and five coloured balls.

The symbolic layer sees only ``labels()``: ``XVisited()`` for every ball visited so far and
``AtX()`` while the fingertip sits at ball X. They come from a monitor that watches every
physics step, not from the operators' bookkeeping, and a visit is a *stop*: the fingertip
within ``VISIT_RADIUS`` of the ball's centre and slower than ``STOP_SPEED``. Sweeping over a
ball on the way to another does not count, and a ball whose prerequisites
(``Precedences``) are not all visited registers nothing at all, neither its Visited nor its
At atom: the arm stops on it and the labels stay as they were.

``GoToX()`` drives the fingertip to ball X with a controller (by default the shipped
SAC + HER policy, ``"ik"`` the analytic IK + PD fallback) and stops there. It succeeds
only if the labels then are exactly its effect (X visited, the fingertip at X and at no
other ball); otherwise (X locked, the controller failed, or the fingertip was at X
already) the simulator and the monitor are restored to the state before
(``p.saveState``/``p.restoreState``) and a failure is reported, the convention of
``ltl2pddl.core.world.ExecutionResult``. Its cost is the
number of control steps (1/60 s each) the attempt used.

Every PyBullet call passes this world's own ``physicsClientId``, so several worlds (e.g.
parallel data collection) coexist in one process.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable

import numpy as np

from ltl2pddl.core.symbols import GroundAction, Signature, State, Universe
from ltl2pddl.core.world import ExecutionResult, WorldBase
from ltl2pddl.errors import EngineError, expect_int, expect_type
from skills.blocks.bullet import p
from skills.reacher.arm import ArmState, ReacherArm
from skills.reacher.controllers import ReacherController, make_controller
from skills.reacher.env import SUBSTEPS, observe, random_joints, settled
from skills.reacher.layout import (
    COLOURS,
    RGBA,
    STOP_SPEED,
    VISIT_RADIUS,
    BallLayout,
    Precedences,
)
from skills.reacher.render import dimmed, ring, top_down
from skills.reacher.symbols import (
    ReacherLabels,
    expected_effect,
    goal_colour,
    reacher_universe,
)

MAX_REACH_STEPS = 240
"""Control steps (4 s) a reach may take before it counts as a controller failure; the IK
+ PD controller settled within 80 in 1000 trials (``skills.reacher.evaluation``)."""
FRAME_EVERY = 6
"""Control steps (0.1 s) between the frames handed to ``recorder``."""
BALL_RADIUS = 0.015
"""Drawn radius (m) of a ball; the visit zone (``VISIT_RADIUS``) is a little larger."""
VISITED_RING = 1.6 * BALL_RADIUS
"""Radius (m) of the white ring ``render`` draws around a visited ball."""
START_CLEARANCE = 2 * VISIT_RADIUS
"""A random start keeps the fingertip this far from every ball, so no episode begins at
(or, stopped, registering) a ball."""


class ReacherWorld(ReacherLabels, WorldBase):
    """A ``SymbolicWorld`` (and ``RenderedWorld``) of the Reacher and its five balls.

    The balls lie where ``layout`` says, by default ``BallLayout.random(seed)``: the world's
    own seed fixes the layout for its lifetime, ``reset(seed)`` only draws a new start
    pose. ``precedences`` defaults to the paper's table (green needs red, yellow needs
    blue). ``stats`` counts executed operators, successes and why the others failed.
    """

    def __init__(self, seed: int = 0, layout: BallLayout | None = None,
                 precedences: Precedences | None = None,
                 controller: str | ReacherController = "learned", gui: bool = False,
                 max_reach_steps: int = MAX_REACH_STEPS) -> None:
        seed = expect_int(seed, "ReacherWorld: seed", 0, 2**32 - 1)
        expect_type(layout, (BallLayout, type(None)), "ReacherWorld: layout")
        expect_type(precedences, (Precedences, type(None)), "ReacherWorld: precedences")
        self.max_reach_steps = expect_int(max_reach_steps, "ReacherWorld: max_reach_steps", 1)
        self.layout = layout if layout is not None else BallLayout.random(seed)
        self.precedences = precedences if precedences is not None else Precedences.default()
        self.controller: ReacherController = (make_controller(controller)
                                              if isinstance(controller, str) else controller)
        self.recorder: Callable[[np.ndarray], None] | None = None
        """Called with an RGB frame every ``FRAME_EVERY`` control steps (for videos)."""
        self._universe = reacher_universe()
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        self._closed = False
        self._p = {"physicsClientId": self.client}
        self.arm = ReacherArm(self.client)
        self.balls: dict[str, int] = {}
        for colour, (x, y) in self.layout.positions:
            shape = p.createVisualShape(p.GEOM_SPHERE, radius=BALL_RADIUS,
                                        rgbaColor=RGBA[colour], **self._p)
            # no collision shape: the balls are markers the arm passes through
            self.balls[colour] = p.createMultiBody(0.0, -1, shape, (x, y, 0.0), **self._p)
        self._drawn_locked: dict[str, bool] = {c: False for c in COLOURS}
        self.visited: frozenset[str] = frozenset()
        self.at: str | None = None
        self.control_steps = 0
        self.physics_steps = 0
        self.last_outcome: State | None = None
        """Labels right after the last attempt, before any rollback (diagnosis)."""
        self.stats = {"executed": 0, "success": 0, "already_there": 0, "locked": 0,
                      "effect_failed": 0}
        self.reset(seed)

    # ---- SymbolicWorld -------------------------------------------------------------

    @property
    def universe(self) -> Universe:
        return self._universe

    @property
    def signature(self) -> Signature:
        return self._universe.signature

    def reset(self, seed: int | None = None) -> State:
        """A random start pose at rest, clear of every ball; nothing visited."""
        rng = random.Random(f"reacher-start:{seed}") if seed is not None else random.Random()
        for _ in range(10_000):
            q = random_joints(rng)
            self.arm.set_joints(q)
            tip = self.arm.state().tip
            if all(math.dist(tip, xy) >= START_CLEARANCE for _, xy in self.layout.positions):
                break
        else:
            raise EngineError("no start pose clear of the balls found in 10000 draws")
        self.visited, self.at = frozenset(), None
        self.control_steps = self.physics_steps = 0
        return self.labels()

    def execute(self, action: GroundAction) -> ExecutionResult:
        """Drive to the action's ball; keep the outcome only if it is exactly the effect.

        Already at the ball, the operator fails without moving (cost 0). A locked ball is
        driven to all the same, since only the labels can tell the agent it was locked,
        and the attempt's control steps are its cost even though it is rolled back.
        """
        expect_type(action, GroundAction, "ReacherWorld.execute: action")
        colour = goal_colour(action)
        self.stats["executed"] += 1
        before = self.labels()
        if self.at == colour:
            self.stats["already_there"] += 1
            self.last_outcome = before
            return ExecutionResult(before, False, 0.0)
        locked = not self.precedences.unlocked(colour, self.visited)
        saved = p.saveState(**self._p)
        memory = (self.visited, self.at)
        start = self.control_steps
        self._reach(self.layout.position(colour))
        cost = float(self.control_steps - start)
        after = self.labels()
        self.last_outcome = after
        if after == expected_effect(before, colour):
            p.removeState(saved, **self._p)
            self.stats["success"] += 1
            return ExecutionResult(after, True, cost)
        p.restoreState(saved, **self._p)
        p.removeState(saved, **self._p)
        self.visited, self.at = memory
        self.stats["locked" if locked else "effect_failed"] += 1
        # an unlocked ball missed is the controller's failure, not the precedence's
        return ExecutionResult(self.labels(), False, cost, disturbed=not locked)

    def close(self) -> None:
        """Disconnect this world's physics client (others are untouched); idempotent.

        A flag, not ``p.isConnected``, decides: PyBullet reuses client ids, so a second
        ``close`` could otherwise disconnect a newer world.
        """
        if not self._closed:
            self._closed = True
            p.disconnect(self.client)

    # ---- RenderedWorld -------------------------------------------------------------

    def render(self, width: int = 320, height: int = 320) -> np.ndarray:
        """The scene from above (TinyRenderer); balls still locked are drawn dimmed, and
        visited ones ringed in white."""
        for colour, body in self.balls.items():
            locked = not self.precedences.unlocked(colour, self.visited)
            if locked != self._drawn_locked[colour]:
                rgba = dimmed(RGBA[colour]) if locked else RGBA[colour]
                p.changeVisualShape(body, -1, rgbaColor=rgba, **self._p)
                self._drawn_locked[colour] = locked
        image = top_down(self.client, width, height)
        for colour in self.visited:
            ring(image, self.layout.position(colour), VISITED_RING)
        return image

    # ---- the low level ---------------------------------------------------------------

    def control_step(self, action: np.ndarray | tuple[float, float]) -> ArmState:
        """One control step: ``SUBSTEPS`` physics steps under the torque ``action`` (in
        [-1, 1]), the visit monitor after each; a frame to ``recorder`` every
        ``FRAME_EVERY`` steps. Skills are made of these; tests and policies may call it."""
        for _ in range(SUBSTEPS):
            self.arm.step(action)
            self.physics_steps += 1
            self._monitor()
        self.control_steps += 1
        if self.recorder is not None and self.control_steps % FRAME_EVERY == 0:
            self.recorder(self.render())
        return self.arm.state()

    def _monitor(self) -> None:
        """Update At and Visited from the fingertip: leaving a ball's radius ends At; a
        stop inside one registers it, if its prerequisites have been visited."""
        state = self.arm.state()
        if self.at is not None and math.dist(state.tip, self.layout.position(self.at)) \
                > VISIT_RADIUS:
            self.at = None
        if state.speed >= STOP_SPEED:
            return
        ball = self.layout.ball_at(state.tip)
        if ball is not None and self.precedences.unlocked(ball, self.visited):
            self.visited = self.visited | {ball}
            self.at = ball

    def _reach(self, goal: tuple[float, float]) -> bool:
        """Run the controller towards ``goal`` until the fingertip settles there (True) or
        ``max_reach_steps`` pass (False)."""
        state = self.arm.state()
        obs = observe(state, goal)
        self.controller.begin(obs)
        for _ in range(self.max_reach_steps):
            state = self.control_step(self.controller.act(obs))
            obs = observe(state, goal)
            if settled(state, goal):
                return True
        return False
