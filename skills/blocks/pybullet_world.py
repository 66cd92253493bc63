"""The paper's block-stacking world in PyBullet: a Franka Panda and coloured cubes.

The symbolic layer only ever sees ``labels()``, which is read from the simulator's
poses and contacts rather than from bookkeeping, so a skill that knocks a tower over
shows up as a wrong successor instead of being hidden. A skill is a fixed sequence of
hand targets from the cubes' poses (above, descend, close, lift, move, descend,
release); a ``Controller`` moves the hand between them: the learned SAC+HER reaching
policy or straight IK lines (``skills.blocks.controllers``). Grasp and release are
scripted. A skill whose precondition does not hold in the labels, or whose outcome is
not the operator's effect, is undone with ``p.restoreState`` and reported as a failure,
the convention of ``ltl2pddl.core.world.ExecutionResult``.

Every PyBullet call passes this world's own ``physicsClientId`` so several worlds
(e.g. parallel data collection) can coexist in one process.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ltl2pddl.core.symbols import Atom, GroundAction, Object, State, Universe
from ltl2pddl.core.world import ExecutionResult, WorldBase
from ltl2pddl.errors import InputError, UnknownName
from skills.blocks.arm import (
    ARM_JOINTS,
    EE_LINK,
    FINGERS,
    HOME,
    arm_ik,
    command_arm,
    ee_position,
    load_panda,
)
from skills.blocks.bullet import p, pybullet_data
from skills.blocks.controllers import Controller, make_controller
from skills.blocks.symbolic_world import block_names, blocks_signature, blocks_successor

BLOCK = 0.04
"""Cube edge length in metres (the Panda opens to 8 cm, so 4 cm cubes fit easily)."""

RGBA = {
    "red": (0.9, 0.1, 0.1, 1.0),
    "blue": (0.1, 0.2, 0.9, 1.0),
    "green": (0.1, 0.8, 0.2, 1.0),
    "yellow": (0.95, 0.9, 0.1, 1.0),
    "purple": (0.6, 0.2, 0.8, 1.0),
    "orange": (1.0, 0.55, 0.0, 1.0),
    "cyan": (0.0, 0.85, 0.9, 1.0),
    "pink": (1.0, 0.5, 0.75, 1.0),
}

XY_TOL = 0.4 * BLOCK
"""How far a block may sit off-centre on another and still count as On (labelling)."""
Z_TOL = 0.25 * BLOCK
CONTACT = 0.003
"""Closest-point distance treated as touching: ``getClosestPoints`` is computed on
demand, so it is right even straight after ``restoreState`` (contact caches are not)."""

FRAME_EVERY = 24
"""Physics steps (1/10 s at 240 Hz) between the frames handed to ``recorder``."""

TABLE_SPOTS: tuple[tuple[float, float], ...] = tuple(
    (x, y) for x in (0.33, 0.6) for y in (-0.3, -0.18, -0.06, 0.06, 0.18, 0.3)
)
"""Grid of table positions inside the Panda's top-down workspace; the x spacing clears
the hand's length and the y spacing its width, so a grasp never brushes a tower."""


@dataclass(frozen=True)
class _Grasp:
    """A scripted grasp: the fixed constraint holding ``block`` to the hand."""

    block: str
    constraint: int
    parent_pos: tuple[float, float, float]
    parent_orn: tuple[float, float, float, float]


class BulletBlocksWorld(WorldBase):
    """A ``SymbolicWorld`` of ``n`` physical cubes on a table in front of a Panda.

    ``reset(seed)`` draws towers with the same random procedure as
    ``skills.blocks.symbolic_world.BlocksWorld`` (so a seed gives the same symbolic start
    in both worlds) and places them on random table spots. ``stats`` counts
    executed skills, successes and physical failures (precondition held but the
    effect was not achieved) so the reliability of the skills can be reported.
    """

    def __init__(self, n: int = 4, seed: int = 0, gui: bool = False,
                 controller: str | Controller = "ik",
                 policy_path: Path | str | None = None, disturbance: float = 0.0) -> None:
        if not 2 <= n <= len(RGBA):
            raise InputError(f"the PyBullet blocks world has 2..{len(RGBA)} cubes, got {n}")
        if n > len(TABLE_SPOTS):
            raise InputError("more blocks than table spots")
        if not 0.0 <= disturbance <= 1.0:
            raise InputError(f"disturbance is a probability in [0, 1], got {disturbance}")
        self.n = n
        self.controller: Controller = (make_controller(controller, policy_path)
                                       if isinstance(controller, str) else controller)
        self.recorder: Callable[[np.ndarray], None] | None = None
        """Called with an RGB frame every ``FRAME_EVERY`` physics steps (for videos)."""
        self.names = block_names(n)
        self._universe = Universe(blocks_signature(), tuple(Object(b, "block")
                                                              for b in self.names))
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        self._closed = False
        self._p = {"physicsClientId": self.client}
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), **self._p)
        p.setGravity(0, 0, -9.81, **self._p)
        self.plane = p.loadURDF("plane.urdf", **self._p)
        self.robot = load_panda(self.client)
        for finger in FINGERS:
            p.changeDynamics(self.robot, finger, lateralFriction=1.5, **self._p)
        half = BLOCK / 2
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=(half, half, half), **self._p)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=(half, half, half), **self._p)
        self.bodies: dict[str, int] = {}
        for i, name in enumerate(self.names):
            body = p.createMultiBody(0.1, col, vis, (1.0, i * 0.1, half), **self._p)
            p.changeVisualShape(body, -1, rgbaColor=RGBA[name], **self._p)
            p.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.001, **self._p)
            self.bodies[name] = body
        self._grasp: _Grasp | None = None
        self.last_outcome: State | None = None
        """Labels right after the last physical attempt, before any rollback (diagnosis)."""
        self.steps = 0
        self.stats = {"executed": 0, "success": 0, "precondition_failed": 0,
                      "effect_failed": 0, "disturbed": 0}
        self.disturbance = disturbance
        """Chance that, after a successful skill, someone else moves a cube (``_disturb``):
        the outcome then differs from the model's prediction, which is what makes
        ``ltl2pddl.execution.follow`` replan. Zero for data collection."""
        self._disturb_rng = random.Random(0)
        self.reset(seed)

    # ---- SymbolicWorld -------------------------------------------------------------

    @property
    def universe(self) -> Universe:
        return self._universe

    def close(self) -> None:
        """Disconnect this world's physics client (others are untouched); idempotent.

        The world is unusable afterwards. A flag, not ``p.isConnected``, decides: PyBullet
        reuses client ids, so a second ``close`` could otherwise disconnect a newer world.
        """
        if not self._closed:
            self._closed = True
            p.disconnect(self.client)

    def reset(self, seed: int | None = None) -> State:
        """Random towers on random table spots, arm at home with the gripper open."""
        rng = random.Random(seed)
        self._disturb_rng = random.Random(f"disturb:{seed}")
        order = list(self.names)
        rng.shuffle(order)
        towers: list[list[str]] = []
        for block in order:
            if towers and rng.random() < 0.5:
                rng.choice(towers).append(block)
            else:
                towers.append([block])
        self._release()
        for joint, q in zip(ARM_JOINTS, HOME, strict=True):
            p.resetJointState(self.robot, joint, q, **self._p)
        for finger in FINGERS:
            p.resetJointState(self.robot, finger, 0.04, **self._p)
        for i, body in enumerate(self.bodies.values()):
            # park every cube apart first so none is dropped into one not yet moved
            p.resetBasePositionAndOrientation(body, (2.0, i * 0.2, 1.0), (0, 0, 0, 1),
                                              **self._p)
        p.stepSimulation(**self._p)  # drops the stale contact manifolds of the old poses
        spots = rng.sample(TABLE_SPOTS, len(towers))
        for tower, (x, y) in zip(towers, spots, strict=True):
            for level, block in enumerate(tower):
                z = BLOCK / 2 + level * (BLOCK + 0.0005)
                p.resetBasePositionAndOrientation(self.bodies[block], (x, y, z), (0, 0, 0, 1),
                                                  **self._p)
                p.resetBaseVelocity(self.bodies[block], (0, 0, 0), (0, 0, 0), **self._p)
        self.command_arm(HOME)
        self._command_fingers(0.04)
        self.simulate(30)
        self.steps = 0
        return self.labels()

    def labels(self) -> State:
        """L(s) from poses and closest points; the held block is on nothing."""
        pos = {b: self.block_position(b) for b in self.names}
        held = [b for b in self.names if self._is_held(b, pos)]
        atoms: set[Atom] = {Atom("Holding", (b,)) for b in held}
        if not held:
            atoms.add(Atom("GripperEmpty"))
        supported: dict[str, list[str]] = {b: [] for b in self.names}
        for x in self.names:
            if x in held:
                continue
            if abs(pos[x][2] - BLOCK / 2) < Z_TOL and self._touch(self.bodies[x], self.plane):
                atoms.add(Atom("OnTable", (x,)))
            for y in self.names:
                if y != x and self._rests_on(x, y, pos):
                    atoms.add(Atom("On", (x, y)))
            for y in self.names:
                if y != x and y not in held and pos[y][2] > pos[x][2] + BLOCK / 2 \
                        and self._touch(self.bodies[x], self.bodies[y]):
                    supported[x].append(y)
        atoms.update(Atom("TopEmpty", (b,)) for b in self.names
                     if b not in held and not supported[b])
        return frozenset(atoms)

    def local_actions(self) -> list[GroundAction]:
        """The groundings whose precondition holds in the labels (as ``BlocksWorld``)."""
        state = self.labels()
        tops = [b for b in self.names if Atom("TopEmpty", (b,)) in state]
        held = [b for b in self.names if Atom("Holding", (b,)) in state]
        if Atom("GripperEmpty") in state:
            return [GroundAction("Pick", (t,)) for t in tops]
        actions = [GroundAction("Place", (h, t)) for h in held for t in tops if t != h]
        return actions + [GroundAction("PutOnTable", (h,)) for h in held]

    def all_actions(self) -> list[GroundAction]:
        sig = self._universe.signature
        return [g for op in sig.operators for g in self._universe.groundings(op)]

    def execute(self, action: GroundAction) -> ExecutionResult:
        """Run the skill; on a failed precondition or effect restore the saved state.

        The cost is the number of simulation steps used, including those of a failed
        attempt (the effort was spent even though the world was rolled back); a
        precondition that fails in the labels costs nothing since the arm never moves.
        """
        if action.operator not in ("Pick", "Place", "PutOnTable"):
            raise UnknownName(f"unknown blocks operator {action.operator!r}")
        self.stats["executed"] += 1
        before = self.labels()
        expected = self._expected(before, action)
        if expected is None:
            self.stats["precondition_failed"] += 1
            return ExecutionResult(before, False, 0.0)
        saved = p.saveState(**self._p)
        grasp_before = self._grasp
        start = self.steps
        if action.operator == "Pick":
            self._pick(action.args[0])
        elif action.operator == "Place":
            self._place(action.args[1])
        else:
            spot = self.free_spot()
            if spot is not None:
                self._put_down(spot, BLOCK / 2)
        after = self.labels()
        self.last_outcome = after
        cost = float(self.steps - start)
        if after == expected:
            p.removeState(saved, **self._p)
            self.stats["success"] += 1
            disturbed = bool(self.disturbance) and \
                self._disturb_rng.random() < self.disturbance
            if disturbed:
                self._disturb()
                after = self.labels()
            return ExecutionResult(after, True, cost, disturbed=disturbed)
        self._restore(saved, grasp_before)
        p.removeState(saved, **self._p)
        self.stats["effect_failed"] += 1
        # the operator's conditions held (``_expected``): the skill slipped, not the rule
        return ExecutionResult(self.labels(), False, cost, disturbed=True)

    def _disturb(self) -> None:
        """Someone else moves a cube: a clear cube on a tower goes to a free table spot,
        or a clear cube on the table goes on top of another clear cube."""
        state = self.labels()
        clear = [b for b in self.names if Atom("TopEmpty", (b,)) in state]
        if not clear:
            return
        cube = self._disturb_rng.choice(clear)
        others = [b for b in clear if b != cube]
        spot = self.free_spot()
        if Atom("OnTable", (cube,)) in state and others:
            x, y, z = self.block_position(self._disturb_rng.choice(others))
            target = (x, y, z + BLOCK + 0.0005)
        elif spot is not None and Atom("OnTable", (cube,)) not in state:
            target = (spot[0], spot[1], BLOCK / 2)
        else:
            return
        p.resetBasePositionAndOrientation(self.bodies[cube], target, (0, 0, 0, 1), **self._p)
        p.resetBaseVelocity(self.bodies[cube], (0, 0, 0), (0, 0, 0), **self._p)
        self.simulate(30)
        self.stats["disturbed"] += 1

    def render(self, width: int = 320, height: int = 240) -> np.ndarray:
        """An RGB image of the scene from the front left (the whole arm and every table
        spot in view), via the CPU TinyRenderer."""
        view = p.computeViewMatrix((1.3, 0.65, 0.9), (0.33, 0.0, 0.17), (0, 0, 1), **self._p)
        proj = p.computeProjectionMatrixFOV(45, width / height, 0.05, 5.0, **self._p)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj,
                                            renderer=p.ER_TINY_RENDERER, **self._p)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    # ---- symbolic check --------------------------------------------------------------

    def _expected(self, state: State, action: GroundAction) -> State | None:
        """The operator's successor of ``state``, or None when its precondition fails.

        Used as the skill's success test: the effect must be achieved and nothing else
        (another tower) may have been disturbed. PutOnTable also needs a free table spot.
        """
        if action.operator == "PutOnTable" and self.free_spot() is None:
            return None
        return blocks_successor(state, action)

    # ---- skills --------------------------------------------------------------------

    def safe_height(self) -> float:
        """Travel height: a held cube (hanging 2.5 cm below the hand) clears a tower of
        all the other cubes by 3 cm."""
        return BLOCK * self.n + 0.055

    def _move(self, target: tuple[float, float, float], fine: bool = False) -> bool:
        return self.controller.move_to(self, target, fine)

    def _pick(self, x: str) -> None:
        bx, by, bz = self.block_position(x)
        grasp_z = bz + 0.005
        self._command_fingers(0.04)
        self._move((bx, by, self.safe_height()))
        self._move((bx, by, grasp_z + 0.05))
        self._move((bx, by, grasp_z), fine=True)
        self._command_fingers(0.0, force=40.0)
        self.simulate(60)
        if not all(self._touch(self.robot, self.bodies[x], link) for link in FINGERS):
            return
        self._attach(x)
        self._move((bx, by, grasp_z + 0.05), fine=True)
        self._move((bx, by, self.safe_height()))

    def _place(self, y: str) -> None:
        yx, yy, yz = self.block_position(y)
        self._put_down((yx, yy), yz + BLOCK)

    def _put_down(self, xy: tuple[float, float], block_z: float) -> None:
        """Carry the held block above ``xy``, lower its centre to ``block_z``, release.

        The hand aims at ``xy`` plus the block's offset in the grasp, so a cube held
        off-centre still lands centred.
        """
        if self._grasp is None:
            return
        held = self.block_position(self._grasp.block)
        hand = self.ee_position()
        dx, dy, dz = (float(hand[k] - held[k]) for k in range(3))
        x, y = xy[0] + dx, xy[1] + dy
        self._move((float(hand[0]), float(hand[1]), self.safe_height()))
        self._move((x, y, self.safe_height()))
        self._move((x, y, block_z + dz + 0.05))
        self._move((x, y, block_z + dz + 0.002), fine=True)
        self._release()
        self._command_fingers(0.04)
        self.simulate(40)
        self._move((x, y, block_z + dz + 0.06), fine=True)
        self._move((x, y, self.safe_height()))
        self.simulate(20)

    def free_spot(self) -> tuple[float, float] | None:
        """The first table spot with no block (held one excluded) within a cube's reach."""
        held = self._grasp.block if self._grasp else None
        occupied = [self.block_position(b)[:2] for b in self.names if b != held]
        for sx, sy in TABLE_SPOTS:
            if all(math.hypot(sx - ox, sy - oy) > 2 * BLOCK for ox, oy in occupied):
                return (sx, sy)
        return None

    # ---- low level -----------------------------------------------------------------

    def block_position(self, block: str) -> tuple[float, float, float]:
        pos, _ = p.getBasePositionAndOrientation(self.bodies[block], **self._p)
        return (float(pos[0]), float(pos[1]), float(pos[2]))

    # ---- Arm: what a controller drives -------------------------------------------

    def ee_position(self) -> np.ndarray:
        return ee_position(self.client, self.robot)

    def ik(self, target: tuple[float, float, float] | np.ndarray) -> list[float]:
        return arm_ik(self.client, self.robot, target)

    def command_arm(self, q: tuple[float, ...] | list[float]) -> None:
        command_arm(self.client, self.robot, q)

    def simulate(self, steps: int) -> None:
        """Advance physics; every ``FRAME_EVERY`` steps hand a frame to ``recorder``."""
        for _ in range(steps):
            p.stepSimulation(**self._p)
            self.steps += 1
            if self.recorder is not None and self.steps % FRAME_EVERY == 0:
                self.recorder(self.render())

    def _touch(self, a: int, b: int, link_a: int | None = None) -> bool:
        """Whether bodies (or link ``link_a`` of ``a``) are within ``CONTACT``."""
        if link_a is None:
            return bool(p.getClosestPoints(a, b, CONTACT, **self._p))
        return bool(p.getClosestPoints(a, b, CONTACT, linkIndexA=link_a, **self._p))

    def _rests_on(self, x: str, y: str, pos: dict[str, tuple[float, float, float]]) -> bool:
        (ax, ay, az), (bx, by, bz) = pos[x], pos[y]
        aligned = abs(ax - bx) < XY_TOL and abs(ay - by) < XY_TOL
        stacked = abs(az - bz - BLOCK) < Z_TOL
        return aligned and stacked and self._touch(self.bodies[x], self.bodies[y])

    def _is_held(self, block: str, pos: dict[str, tuple[float, float, float]]) -> bool:
        """Attached to (or squeezed between) the fingers and touching nothing below."""
        body = self.bodies[block]
        attached = self._grasp is not None and self._grasp.block == block
        pinched = all(self._touch(self.robot, body, link) for link in FINGERS)
        if not (attached or pinched):
            return False
        if self._touch(body, self.plane):
            return False
        return not any(o != block and pos[o][2] < pos[block][2] - BLOCK / 2
                       and self._touch(body, self.bodies[o]) for o in self.names)

    def _command_fingers(self, width: float, force: float = 40.0) -> None:
        p.setJointMotorControlArray(self.robot, list(FINGERS), p.POSITION_CONTROL,
                                    targetPositions=[width, width], forces=[force, force],
                                    **self._p)

    def _attach(self, block: str) -> None:
        """The scripted grasp: fix the cube to the hand where the fingers hold it."""
        hand_pos, hand_orn = p.getLinkState(self.robot, EE_LINK, **self._p)[4:6]
        cube_pos, cube_orn = p.getBasePositionAndOrientation(self.bodies[block], **self._p)
        inv_pos, inv_orn = p.invertTransform(hand_pos, hand_orn)
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, cube_pos, cube_orn)
        self._make_constraint(block, tuple(rel_pos), tuple(rel_orn))

    def _make_constraint(self, block: str, rel_pos: tuple[float, float, float],
                         rel_orn: tuple[float, float, float, float]) -> None:
        cid = p.createConstraint(self.robot, EE_LINK, self.bodies[block], -1, p.JOINT_FIXED,
                                 (0, 0, 0), rel_pos, (0, 0, 0), rel_orn, (0, 0, 0, 1),
                                 **self._p)
        p.changeConstraint(cid, maxForce=200.0, **self._p)
        self._grasp = _Grasp(block, cid, rel_pos, rel_orn)

    def _release(self) -> None:
        if self._grasp is not None:
            p.removeConstraint(self._grasp.constraint, **self._p)
            self._grasp = None

    def _restore(self, saved: int, grasp: _Grasp | None) -> None:
        """Roll back poses, and the grasp constraint and motor targets, which
        ``restoreState`` does not cover."""
        self._release()
        p.restoreState(saved, **self._p)
        if grasp is not None:
            self._make_constraint(grasp.block, grasp.parent_pos, grasp.parent_orn)
        q = [p.getJointState(self.robot, j, **self._p)[0] for j in ARM_JOINTS]
        self.command_arm(q)
        self._command_fingers(0.0 if grasp is not None else 0.04)
