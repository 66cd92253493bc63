"""The PyBullet block-stacking world: labels read from physics, skills obey the rules."""

from __future__ import annotations

import random
import subprocess
import sys
from collections.abc import Iterator

import numpy as np
import pytest

from ltl2pddl.core.symbols import Atom, GroundAction, State
from ltl2pddl.core.world import SymbolicWorld
from skills.blocks import BulletBlocksWorld
from skills.blocks.symbolic_world import BlocksWorld
from tests.clumsy import Clumsy

pytestmark = pytest.mark.pybullet


@pytest.fixture(scope="module")
def world() -> Iterator[BulletBlocksWorld]:
    """One simulator for the module: connecting and loading the Panda is the slow part."""
    w = BulletBlocksWorld(n=4, seed=0)
    yield w
    w.close()


def act(op: str, *args: str) -> GroundAction:
    return GroundAction(op, args)


def assert_consistent(state: State, names: tuple[str, ...]) -> None:
    """Each block is on the table, on one block or held; TopEmpty exactly at tops."""
    held = {a.args[0] for a in state if a.predicate == "Holding"}
    assert len(held) <= 1
    assert (Atom("GripperEmpty") in state) == (not held)
    for b in names:
        below = [a for a in state if a.predicate == "On" and a.args[0] == b]
        places = len(below) + (Atom("OnTable", (b,)) in state) + (b in held)
        assert places == 1, (b, sorted(map(str, state)))
        covered = any(a.predicate == "On" and a.args[1] == b for a in state)
        assert (Atom("TopEmpty", (b,)) in state) == (not covered and b not in held)


def test_reset_labels_are_the_symbolic_start(world: BulletBlocksWorld) -> None:
    assert isinstance(world, SymbolicWorld)
    symbolic = BlocksWorld(4)
    towers = 0
    for seed in range(8):
        state = world.reset(seed)
        assert_consistent(state, world.names)
        assert state == symbolic.reset(seed)
        towers += any(a.predicate == "On" for a in state)
    assert towers >= 3  # the seeds do exercise stacked starts


def test_pick_place_put_on_table(world: BulletBlocksWorld) -> None:
    start = world.reset(0)
    # seed 0: blue on red on green, yellow alone
    assert {Atom("On", ("blue", "red")), Atom("On", ("red", "green"))} <= start

    blocked = world.execute(act("Pick", "red"))
    assert not blocked.success and blocked.state == start == world.labels()

    picked = world.execute(act("Pick", "blue"))
    assert picked.success and picked.cost > 0
    assert Atom("Holding", ("blue",)) in picked.state
    assert Atom("GripperEmpty") not in picked.state
    assert Atom("TopEmpty", ("red",)) in picked.state

    placed = world.execute(act("Place", "blue", "yellow"))
    assert placed.success
    assert Atom("On", ("blue", "yellow")) in placed.state
    assert Atom("TopEmpty", ("yellow",)) not in placed.state
    assert Atom("GripperEmpty") in placed.state

    assert world.execute(act("Pick", "red")).success
    down = world.execute(act("PutOnTable", "red"))
    assert down.success
    assert {Atom("OnTable", ("red",)), Atom("TopEmpty", ("red",))} <= down.state
    assert_consistent(down.state, world.names)


def test_failed_effect_restores_poses_and_grasp(
    world: BulletBlocksWorld, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A skill that runs but misses its effect is rolled back, held block included."""
    world.reset(0)
    assert world.execute(act("Pick", "blue")).success
    before = world.labels()
    poses = {b: np.array(world.block_position(b)) for b in world.names}
    monkeypatch.setattr(world, "controller", Clumsy(world.controller))
    result = world.execute(act("Place", "blue", "yellow"))  # moves, releases beside yellow
    monkeypatch.undo()
    assert not result.success and result.cost > 0
    assert result.disturbed  # the skill slipped where Place's conditions held: not the rule
    assert result.state == before == world.labels()
    for b in world.names:
        assert np.allclose(world.block_position(b), poses[b], atol=2e-3), b
    world.simulate(50)  # the grasp constraint was re-created: blue stays in the hand
    assert world.labels() == before
    assert world.execute(act("Place", "blue", "yellow")).success


def test_someone_else_moving_a_cube_is_reported_as_a_disturbance(
    world: BulletBlocksWorld, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The outcome then is not the operator's: an adapting run must not learn from it."""
    world.reset(3)
    symbolic = BlocksWorld(4)
    symbolic.reset(3)
    monkeypatch.setattr(world, "disturbance", 1.0)
    action = sorted(world.local_actions(), key=str)[0]
    got, want = world.execute(action), symbolic.execute(action)
    assert got.success and got.disturbed and world.stats["disturbed"] >= 1
    assert got.state != want.state  # a cube moved besides the operator's effect


def test_random_walk_follows_the_symbolic_rules(world: BulletBlocksWorld) -> None:
    """Mostly applicable operators, some arbitrary ones: every successor as BlocksWorld."""
    executed = succeeded = 0
    physical_failures = world.stats["effect_failed"]
    for seed in (3, 7):
        world.reset(seed)
        symbolic = BlocksWorld(4)
        symbolic.reset(seed)
        rng = random.Random(seed)
        for _ in range(15):
            pool = world.local_actions() if rng.random() < 0.75 else world.all_actions()
            assert sorted(map(str, world.local_actions())) == sorted(
                map(str, symbolic.local_actions()))
            action = rng.choice(pool)
            got, want = world.execute(action), symbolic.execute(action)
            assert got.success == want.success, action
            assert got.state == want.state, action
            assert not got.disturbed, action  # a refused operator is the rule's answer
            executed += 1
            succeeded += got.success
    assert world.stats["effect_failed"] == physical_failures
    assert succeeded >= executed // 2


@pytest.mark.slow
def test_learned_symbolic_model_predicts_the_physical_successors(
    world: BulletBlocksWorld,
) -> None:
    """Rules learned from the symbolic world alone transfer to the PyBullet one."""
    from learners import learn_model
    from ltl2pddl.data.collect import collect_dataset

    model = learn_model(collect_dataset(BlocksWorld(4), 50, 60, seed=0), progress=False)
    state = world.reset(11)
    rng = random.Random(11)
    for _ in range(12):
        pool = world.local_actions() if rng.random() < 0.75 else world.all_actions()
        action = rng.choice(pool)
        result = world.execute(action)
        assert model.predict(state, action, world.universe) == result.state, action
        state = result.state


def test_worlds_coexist_and_render() -> None:
    """Own physics clients: stepping one world does not touch another's cubes."""
    a, b = BulletBlocksWorld(n=3, seed=1), BulletBlocksWorld(n=3, seed=2)
    try:
        assert a.client != b.client
        start_b = b.labels()
        assert a.execute(a.local_actions()[0]).success
        assert b.labels() == start_b
        image = a.render(64, 48)
        assert image.shape == (48, 64, 3) and image.dtype == np.uint8
        assert image.std() > 0
    finally:
        a.close()
        b.close()


def test_closing_disconnects_once_and_spares_newer_worlds() -> None:
    """``with`` disconnects the world's client; closing again does nothing, even after
    PyBullet has handed the same client id to a newer world."""
    import pybullet as p

    with BulletBlocksWorld(n=2, seed=0) as old:
        assert p.isConnected(old.client)
    assert not p.isConnected(old.client)
    old.close()
    new = BulletBlocksWorld(n=2, seed=0)
    try:
        old.close()
        assert p.isConnected(new.client)
        assert Atom("GripperEmpty") in new.labels()
    finally:
        new.close()


def test_import_skills_blocks_does_not_load_pybullet() -> None:
    code = "import sys, skills.blocks; assert 'pybullet' not in sys.modules, 'pybullet loaded'"
    subprocess.run([sys.executable, "-c", code], check=True)
