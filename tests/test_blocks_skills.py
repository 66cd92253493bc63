"""The blocks skills built on the learned reaching policy, the labelling, and critic costs."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest

from ltl2pddl.core.symbols import Atom, GroundAction
from skills.blocks.controllers import (
    IKController,
    PolicyController,
    make_controller,
)
from skills.blocks.costs import critic_costs
from skills.blocks.evaluation import skill_trials
from skills.blocks.pybullet_world import BLOCK, BulletBlocksWorld
from tests.clumsy import Clumsy

pytestmark = pytest.mark.pybullet


@pytest.fixture(scope="module")
def world() -> Iterator[BulletBlocksWorld]:
    w = BulletBlocksWorld(n=4, seed=0, controller="learned")
    yield w
    w.close()


def pose(world: BulletBlocksWorld, block: str, xyz: tuple[float, float, float]) -> None:
    p.resetBasePositionAndOrientation(world.bodies[block], xyz, (0, 0, 0, 1),
                                      physicsClientId=world.client)


def test_learned_skills_do_pick_place_and_put_down(world: BulletBlocksWorld) -> None:
    """Fixed seed 0: blue on red on green, yellow alone; each skill's exact effect."""
    assert isinstance(world.controller, PolicyController)
    start = world.reset(0)
    picked = world.execute(GroundAction("Pick", ("blue",)))
    assert picked.success, sorted(map(str, world.last_outcome or ()))
    assert picked.state == (start - {Atom("On", ("blue", "red")), Atom("GripperEmpty"),
                                     Atom("TopEmpty", ("blue",))}
                            | {Atom("Holding", ("blue",)), Atom("TopEmpty", ("red",))})
    placed = world.execute(GroundAction("Place", ("blue", "yellow")))
    assert placed.success
    assert Atom("On", ("blue", "yellow")) in placed.state
    # the cube really sits centred on yellow, a block higher
    (bx, by, bz), (yx, yy, yz) = world.block_position("blue"), world.block_position("yellow")
    assert abs(bx - yx) < 0.01 and abs(by - yy) < 0.01 and abs(bz - yz - BLOCK) < 0.005
    assert world.execute(GroundAction("Pick", ("red",))).success
    down = world.execute(GroundAction("PutOnTable", ("red",)))
    assert down.success
    assert {Atom("OnTable", ("red",)), Atom("TopEmpty", ("green",)),
            Atom("GripperEmpty")} <= down.state


def test_skill_whose_precondition_fails_changes_nothing(world: BulletBlocksWorld) -> None:
    start = world.reset(0)
    for action in (GroundAction("Pick", ("red",)), GroundAction("Place", ("blue", "red")),
                   GroundAction("PutOnTable", ("yellow",))):
        result = world.execute(action)
        assert not result.success and result.state == start == world.labels()


def test_labels_come_from_poses_not_bookkeeping(world: BulletBlocksWorld) -> None:
    world.reset(0)
    far = {"red": (0.33, -0.3), "blue": (0.6, -0.3), "green": (0.33, 0.3), "yellow": (0.6, 0.3)}
    for b, (x, y) in far.items():
        pose(world, b, (x, y, BLOCK / 2))
    world.simulate(5)
    state = world.labels()
    assert {Atom("OnTable", (b,)) for b in far} | {Atom("TopEmpty", (b,)) for b in far} \
        | {Atom("GripperEmpty")} == state
    # red set exactly on green: On, green covered
    gx, gy, _ = world.block_position("green")
    pose(world, "red", (gx, gy, 1.5 * BLOCK + 0.0005))
    world.simulate(30)
    state = world.labels()
    assert Atom("On", ("red", "green")) in state and Atom("TopEmpty", ("green",)) not in state
    assert Atom("OnTable", ("red",)) not in state
    # red hanging half a cube off green's edge has fallen or tilted: no longer On
    pose(world, "red", (gx + 0.7 * BLOCK, gy, 1.5 * BLOCK + 0.0005))
    world.simulate(240)
    state = world.labels()
    assert Atom("On", ("red", "green")) not in state
    assert Atom("TopEmpty", ("green",)) in state
    # a cube in mid-air (not held) is on nothing and is not held
    pose(world, "blue", (0.45, 0.0, 0.3))
    state = world.labels()
    assert not any(a.args and a.args[0] == "blue" and a.predicate in ("On", "OnTable", "Holding")
                   for a in state)
    assert Atom("GripperEmpty") in state


def test_critic_prices_far_motions_higher(world: BulletBlocksWorld) -> None:
    assert isinstance(world.controller, PolicyController)
    near = np.array([[0.45, 0.0, 0.2]], dtype=np.float32)
    goals = np.array([[0.45, 0.0, 0.2], [0.45, 0.05, 0.2], [0.45, 0.2, 0.2], [0.6, 0.3, 0.05]],
                     dtype=np.float32)
    cost = world.controller.cost_to_go(np.repeat(near, 4, axis=0), goals)
    assert cost[0] < cost[1] < cost[2] < cost[3]
    world.reset(0)
    spots = {"red": (0.33, -0.3), "blue": (0.33, -0.18), "green": (0.6, 0.3),
             "yellow": (0.33, 0.3)}
    for b, (x, y) in spots.items():
        pose(world, b, (x, y, BLOCK / 2))
    world.simulate(5)
    price = critic_costs(world, world.controller)
    assert all(price(a) > 0 for a in world.all_actions())
    # red carried 12 cm to blue is cheaper than 70 cm across the table to green
    assert price(GroundAction("Place", ("red", "blue"))) \
        < price(GroundAction("Place", ("red", "green")))


def test_skill_trials_count_only_exact_effects(world: BulletBlocksWorld,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    report = skill_trials(world, "Pick", 3, seed=5)
    assert report.trials == 3 and report.successes == 3 and report.mean_sim_steps > 0
    monkeypatch.setattr(world, "controller", Clumsy(world.controller))
    assert skill_trials(world, "Pick", 2, seed=5).successes == 0  # the fingers close beside
    with pytest.raises(ValueError, match="unknown blocks operator"):
        skill_trials(world, "Stack", 1)


def test_controllers_by_name() -> None:
    assert isinstance(make_controller("ik"), IKController)
    with pytest.raises(ValueError, match="choose one of learned, ik"):
        make_controller("pid")
