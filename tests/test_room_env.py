"""The Room domain: what learners, planners and figures rely on."""

from __future__ import annotations

import dataclasses
import random
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from PIL import Image

from ltl2pddl.core.symbols import Atom, GroundAction
from ltl2pddl.core.world import SymbolicWorld
from skills.room import (
    RoomEnv,
    RoomLayout,
    RoomWorld,
    render_ascii,
    render_image,
    render_png,
    room_signature,
)
from skills.room.env import DOWN, LEFT, RIGHT, UP


def fromto(x: str, y: str) -> GroundAction:
    return GroundAction("FromTo", (x, y))


def world_at(start: str, layout: RoomLayout | None = None) -> RoomWorld:
    layout = layout or RoomLayout.default()
    world = RoomWorld(dataclasses.replace(layout, start=start))
    world.reset(seed=0)
    return world


def expected_labels(layout: RoomLayout, start: str) -> frozenset[Atom]:
    atoms = {Atom("At", (start,)), Atom("Visited", (start,))}
    locks = layout.lock_map
    for pair in layout.adjacent_pairs():
        if pair in layout.walls:
            continue
        a, b = sorted(pair)
        if pair in locks:
            atoms |= {Atom("Lock", (a, b, locks[pair])), Atom("Lock", (b, a, locks[pair]))}
        else:
            atoms |= {Atom("Connect", (a, b)), Atom("Connect", (b, a))}
    atoms |= {Atom("RoomHasKey", (room, c)) for c, room, _ in layout.keys}
    return frozenset(atoms)


# ---------------------------------------------------------------------- layout


def test_default_layout_is_the_documented_map() -> None:
    lay = RoomLayout.default()
    assert (lay.rows, lay.cols, lay.room_size) == (4, 4, 5)
    assert 3 <= len(lay.walls) <= 5
    assert lay.colors == ("red", "blue")
    assert RoomLayout.named("default") == lay
    assert hash(lay) == hash(RoomLayout.default())
    assert lay.guarantee_problems() == []
    locked_rooms = {r for a, b, _ in lay.locks for r in (a, b)}
    assert all(room not in locked_rooms for _, room, _ in lay.keys)


def test_unknown_layout_name_lists_the_known_ones() -> None:
    with pytest.raises(KeyError, match="default"):
        RoomLayout.named("nope")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"walls": [("r1", "r99")]}, "unknown room"),
        ({"walls": [("r1", "r6")]}, "not grid neighbours"),
        ({"locks": [("r1", "r3", "red")], "keys": [("red", "r5", (0, 0))]}, "not grid neighbours"),
        ({"locks": [("r1", "r2", "red")]}, "have no key"),
        ({"keys": [("red", "r1", (0, 0))]}, "has no lock"),
        ({"locks": [("r1", "r2", "red")], "keys": [("red", "r1", (2, 2))]}, "centre"),
        ({"locks": [("r1", "r2", "red")], "keys": [("red", "r1", (5, 0))]}, "offset"),
        ({"locks": [("r1", "r2", "red")], "keys": [("red", "r1", (0, 2))]}, "doorstep"),
        ({"walls": [("r1", "r2")], "locks": [("r1", "r2", "red")]}, "wall"),
        ({"start": "r17"}, "start room"),
    ],
)
def test_layout_validation_messages(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        RoomLayout(**kwargs)  # type: ignore[arg-type]


def test_locks_normalise_from_a_mapping() -> None:
    a = RoomLayout(locks={frozenset(("r2", "r1")): "red"}, keys=(("red", "r5", (0, 0)),))  # type: ignore[arg-type]
    b = RoomLayout(locks=(("r2", "r1", "red"),), keys=(("red", "r5", (0, 0)),))
    assert a == b and a.locks == (("r1", "r2", "red"),)


def test_guarantee_check_catches_an_unopenable_lock() -> None:
    # Starting in r1 the agent is shut in by a wall and the red lock, whose key is outside.
    lay = RoomLayout(
        rows=2,
        cols=2,
        walls=frozenset({frozenset(("r1", "r3"))}),
        locks=(("r1", "r2", "red"),),
        keys=(("red", "r4", (0, 0)),),
    )
    problems = lay.guarantee_problems()
    assert any("starting in r1" in p for p in problems)


@pytest.mark.parametrize(("rows", "cols", "locks"), [(4, 4, 2), (3, 5, 3), (5, 5, 4), (2, 3, 1)])
def test_random_layouts_keep_the_guarantees(rows: int, cols: int, locks: int) -> None:
    for seed in range(5):
        lay = RoomLayout.random(rows, cols, n_locks=locks, seed=seed)
        assert lay.guarantee_problems() == []
        assert len(lay.locks) == locks and len(lay.keys) == locks
        assert lay == RoomLayout.random(rows, cols, n_locks=locks, seed=seed)
        for start in lay.room_names:
            assert lay.obtainable_keys(start) == frozenset(lay.colors)


def test_random_layouts_depend_on_the_seed() -> None:
    layouts = {RoomLayout.random(4, 4, 2, seed=s) for s in range(6)}
    assert len(layouts) > 1


def test_random_layout_is_solvable_through_the_skills() -> None:
    """The search in RoomLayout matches what the controllers can actually do."""
    lay = RoomLayout.random(3, 3, n_locks=2, seed=7)
    everything = {Atom("HasKey", (c,)) for c in lay.colors}
    for start in lay.room_names:
        world = world_at(start, lay)
        first = world.env.get_snapshot()
        seen = {(first.pos, first.held, first.opened)}
        frontier = [first]
        found = False
        while frontier and not found:
            snap = frontier.pop()
            for action in world.all_actions():
                world.env.set_snapshot(snap)
                result = world.execute(action)
                nxt = world.env.get_snapshot()
                if everything <= result.state:
                    found = True
                    break
                if (nxt.pos, nxt.held, nxt.opened) not in seen:
                    seen.add((nxt.pos, nxt.held, nxt.opened))
                    frontier.append(nxt)
        assert found, f"keys not all obtainable from {start}"


# ---------------------------------------------------------------------- labels


def test_labels_match_the_layout_at_reset() -> None:
    lay = RoomLayout.default()
    for start in ("r1", "r7", "r16"):
        world = world_at(start)
        assert world.labels() == expected_labels(lay, start)
    world = RoomWorld()
    state = world.reset(seed=3)
    (at,) = [a for a in state if a.predicate == "At"]
    assert state == expected_labels(lay, at.args[0])


def test_universe_and_actions() -> None:
    world = RoomWorld()
    assert isinstance(world, SymbolicWorld)
    names = [o.name for o in world.universe]
    assert names == [f"r{i}" for i in range(1, 17)] + ["red", "blue"]
    assert world.universe.of_type("color") == ("red", "blue")
    assert world.universe.signature == room_signature()
    assert len(world.all_actions()) == 48  # ordered pairs of grid neighbours in 4x4
    world = world_at("r6")
    assert sorted(world.local_actions()) == sorted(
        fromto("r6", y) for y in ("r2", "r10", "r5", "r7")
    )
    sig = room_signature()
    assert sig.predicate("Lock").types == ("room", "room", "color")
    assert sig.operator("FromTo").parameters == (("X", "room"), ("Y", "room"))


def test_world_closes_at_the_end_of_a_with_block(monkeypatch: pytest.MonkeyPatch) -> None:
    """``with RoomWorld() as world`` hands out the world itself and closes its env on
    the way out, also when the block raises; closing again is harmless."""
    closed: list[RoomEnv] = []
    with RoomWorld() as world:
        assert isinstance(world, RoomWorld)
        monkeypatch.setattr(world.env, "close", lambda: closed.append(world.env))
        world.reset(seed=0)
    assert closed == [world.env]
    monkeypatch.undo()
    world.close()
    with pytest.raises(RuntimeError, match="inside"), RoomWorld() as other:
        monkeypatch.setattr(other.env, "close", lambda: closed.append(other.env))
        raise RuntimeError("inside")
    assert closed == [world.env, other.env]


# ---------------------------------------------------------------------- skills


def test_moving_through_a_wall_fails_and_changes_nothing() -> None:
    world = world_at("r5")
    before, snap = world.labels(), world.env.get_snapshot()
    result = world.execute(fromto("r5", "r9"))
    assert not result.success
    assert result.state == before == world.labels()
    assert world.env.get_snapshot() == snap


def test_fromto_requires_being_in_the_source_room() -> None:
    world = world_at("r1")
    before = world.labels()
    result = world.execute(fromto("r2", "r6"))
    assert not result.success and result.state == before


def test_non_neighbours_fail_and_unknown_rooms_raise() -> None:
    world = world_at("r1")
    assert not world.execute(fromto("r1", "r16")).success
    with pytest.raises(KeyError):
        world.execute(fromto("r1", "r99"))
    with pytest.raises(ValueError):
        world.execute(GroundAction("Jump", ("r1",)))


def test_successful_move_updates_at_and_visited() -> None:
    world = world_at("r1")
    result = world.execute(fromto("r1", "r2"))
    assert result.success and result.cost > 0
    assert Atom("At", ("r2",)) in result.state and Atom("At", ("r1",)) not in result.state
    assert {Atom("Visited", ("r1",)), Atom("Visited", ("r2",))} <= result.state
    assert world.route[-1] == world.env.pos
    assert world.layout.room_of_cell(world.env.pos) == "r2"


def test_leaving_a_key_room_collects_its_key() -> None:
    world = world_at("r14")
    before = world.labels()
    assert Atom("RoomHasKey", ("r14", "red")) in before
    result = world.execute(fromto("r14", "r13"))
    assert result.success
    assert result.state - before == {
        Atom("HasKey", ("red",)),
        Atom("At", ("r13",)),
        Atom("Visited", ("r13",)),
    }
    assert before - result.state == {Atom("RoomHasKey", ("r14", "red")), Atom("At", ("r14",))}


def test_locked_door_needs_its_key_then_opens_both_ways() -> None:
    world = world_at("r6")
    before, snap = world.labels(), world.env.get_snapshot()
    failed = world.execute(fromto("r6", "r7"))
    assert not failed.success and failed.cost > 0  # it walked to the door and was stopped
    assert failed.state == before and world.env.get_snapshot() == snap
    assert world.route == [snap.pos]
    for x, y in [("r6", "r10"), ("r10", "r14"), ("r14", "r13"), ("r13", "r14")]:
        assert world.execute(fromto(x, y)).success
    for x, y in [("r14", "r10"), ("r10", "r6")]:
        assert world.execute(fromto(x, y)).success
    assert Atom("HasKey", ("red",)) in world.labels()
    result = world.execute(fromto("r6", "r7"))
    assert result.success
    assert {Atom("Connect", ("r6", "r7")), Atom("Connect", ("r7", "r6"))} <= result.state
    assert not any(a.predicate == "Lock" and "red" in a.args for a in result.state)
    assert Atom("Lock", ("r10", "r11", "blue")) in result.state
    back = world.execute(fromto("r7", "r6"))
    assert back.success and Atom("At", ("r6",)) in back.state


def test_blue_lock_cannot_be_opened_with_the_red_key() -> None:
    world = world_at("r14")
    assert world.execute(fromto("r14", "r10")).success  # collects red
    assert not world.execute(fromto("r10", "r11")).success


def test_worlds_are_reproducible_with_seeds() -> None:
    def episode(seed: int) -> list[tuple[frozenset[Atom], bool, float]]:
        world, rng = RoomWorld(), random.Random(seed)
        out = [(world.reset(seed=seed), True, 0.0)]
        for _ in range(40):
            pool = world.local_actions() if rng.random() < 0.7 else world.all_actions()
            r = world.execute(pool[rng.randrange(len(pool))])
            out.append((r.state, r.success, r.cost))
        return out

    assert episode(5) == episode(5)
    starts = {next(a for a in RoomWorld().reset(seed=s) if a.predicate == "At") for s in range(20)}
    assert len(starts) > 1


# ---------------------------------------------------------------------- low level


def test_env_steps_walls_keys_and_locks() -> None:
    env = RoomEnv(dataclasses.replace(RoomLayout.default(), start="r14"))
    obs, info = env.reset(seed=0)
    assert info["room"] == "r14" and obs in env.observation_space
    assert tuple(obs[:2]) == env.layout.centre_cell("r14")
    for _ in range(5):
        obs, reward, terminated, truncated, _ = env.step(DOWN)
    assert tuple(obs[:2]) == env.layout.room_cell("r14", (4, 2))  # stopped by the wall
    assert (reward, terminated, truncated) == (0.0, False, False)
    env.step(UP)
    obs, *_ = env.step(LEFT)  # onto the red key at (3, 1)
    assert env.held == {"red"} and list(obs[2:]) == [1, 0, 0, 0]
    env.set_snapshot(
        dataclasses.replace(env.get_snapshot(), pos=env.layout.centre_cell("r6"), room="r6")
    )
    for _ in range(3):
        env.step(RIGHT)
    assert env.room == "r6" and Atom("Connect", ("r6", "r7")) in env.labels()  # door open
    obs, *_ = env.step(RIGHT)
    assert env.room == "r7" and list(obs[2:]) == [1, 0, 1, 0]
    env.step(UP)
    assert env.room == "r7"


def test_check_env_passes() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no spec" warning: not made through gymnasium.make
        for mode in (None, "ansi", "rgb_array"):
            check_env(RoomEnv(render_mode=mode))


def test_no_heavy_imports() -> None:
    import subprocess

    code = "import sys, skills.room; print('torch' in sys.modules, 'pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


# ---------------------------------------------------------------------- rendering


def test_ascii_render_shows_the_map() -> None:
    world = world_at("r14")
    world.execute(fromto("r14", "r13"))
    text = render_ascii(world.layout, world, route=world.route)
    rows = text.splitlines()
    lay = world.layout
    assert rows[-1] == "agent in r13; keys held: red"
    assert max(len(r) for r in rows[: lay.height]) == 2 * lay.width
    assert "RR" in text and "BB" in text and "@@" in text and "SS" in text
    picture = "\n".join(rows[: lay.height])
    assert "kr" not in picture and "kb" in picture  # the red key was collected
    assert "keys held: red" in text
    assert RoomEnv(render_mode="ansi").render() is not None


def test_render_png_writes_a_sensible_image(tmp_path: Path) -> None:
    world = world_at("r13")
    world.execute(fromto("r13", "r9"))
    world.execute(fromto("r9", "r10"))
    out = render_png(world, tmp_path / "sub" / "room.png", title="test")
    with Image.open(out) as img:
        assert img.format == "PNG"
        w, h = img.size
        assert 300 <= w <= 2000 and 300 <= h <= 2000
        pixels = np.asarray(img.convert("RGB"))
    # the blue locked door is drawn in blue
    assert (np.abs(pixels.astype(int) - (31, 111, 199)).sum(axis=2) < 30).sum() > 50
    # a world draws its own route by default, its env (which has none) does not
    drawn = np.asarray(render_image(world))
    assert np.array_equal(drawn, np.asarray(render_image(world, route=world.route)))
    assert not np.array_equal(drawn, np.asarray(render_image(world.env)))
    env = RoomEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.dtype == np.uint8


def test_fromto_effects_are_exactly_the_papers_rules() -> None:
    """Random exploration on random layouts: every change is explained by the rules."""
    rng = random.Random(0)
    for seed in range(4):
        world = RoomWorld(RoomLayout.random(4, 4, n_locks=3, seed=seed))
        state = world.reset(seed=seed)
        for _ in range(150):
            pool = world.local_actions() if rng.random() < 0.8 else world.all_actions()
            action = pool[rng.randrange(len(pool))]
            result = world.execute(action)
            x, y = action.args
            if not result.success:
                assert result.state == state
                continue
            added, deleted = result.state - state, state - result.state
            assert Atom("At", (x,)) in deleted and Atom("At", (y,)) in added
            for atom in added - {Atom("At", (y,)), Atom("Visited", (y,))}:
                assert atom.predicate in ("HasKey", "Connect"), atom
                if atom.predicate == "Connect":
                    assert set(atom.args) == {x, y}
                else:
                    assert Atom("RoomHasKey", (x, atom.args[0])) in deleted
            for atom in deleted - {Atom("At", (x,))}:
                assert atom.predicate in ("RoomHasKey", "Lock"), atom
                assert atom.args[0] == x or set(atom.args[:2]) == {x, y}
            state = result.state
