"""The learned Room controller (DQN): the shipped weights, its walks, its refusals, its costs.

No training here: the tests use the shipped policy (``skills/room/data/room_dqn.*``) and,
for the file format, freshly built untrained networks.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from ltl2pddl.errors import InputError, UnknownName
from ltl2pddl.io.files import FileFormatError, RefusingToOverwrite
from skills.room import RoomEnv, RoomLayout
from skills.room.controllers import Direction, run_from_to
from skills.room.env import DELTAS, RIGHT
from skills.room.exit_env import RoomExitEnv
from skills.room.learned import LearnedRoomController, arrival_cell, steps_from_value
from skills.room.local_view import (
    CHANNELS,
    ENV_ACTION,
    GRID,
    OBSERVATION_SIZE,
    local_observation,
    step_limit,
)
from skills.room.policy_file import (
    DEFAULT_POLICY,
    build,
    load_room_policy,
    read_room_description,
    save_room_policy,
)
from skills.room.snapshot import RoomSnapshot

FOUR_DOORS = "r6"
"""In the default layout r6 has a door on every side; the one to r7 is the red lock."""
NEIGHBOURS = {Direction.UP: "r2", Direction.DOWN: "r10", Direction.LEFT: "r5",
              Direction.RIGHT: "r7"}


@pytest.fixture(scope="module")
def controller() -> LearnedRoomController:
    return LearnedRoomController.load()


def _env_at(room: str, cell: tuple[int, int] | None = None,
            held: frozenset[str] = frozenset()) -> RoomEnv:
    env = RoomEnv(RoomLayout.default())
    pos = cell if cell is not None else env.layout.centre_cell(room)
    env.set_snapshot(RoomSnapshot(pos, room, held, frozenset(), frozenset((room,))))
    return env


# ---- the shipped policy and its files ----------------------------------------------------

def test_shipped_weights_are_small_tensors_that_load_without_unpickling() -> None:
    weights = DEFAULT_POLICY.with_suffix(".pt")
    assert weights.stat().st_size < 300_000
    tensors = torch.load(weights, map_location="cpu", weights_only=True)
    assert tensors and all(isinstance(t, torch.Tensor) for t in tensors.values())
    description = read_room_description(DEFAULT_POLICY)
    assert description["net_arch"] == [32, 32]
    assert description["observation_space"].shape == (OBSERVATION_SIZE,)
    model = load_room_policy()
    assert sum(p.numel() for p in model.q_net.parameters()) == sum(
        t.numel() for t in tensors.values())


def _copy_policy(tmp_path: Path) -> Path:
    """A copy of the shipped description and weights (which it names) in ``tmp_path``."""
    for suffix in (".json", ".pt"):
        source = DEFAULT_POLICY.with_suffix(suffix)
        (tmp_path / source.name).write_bytes(source.read_bytes())
    return tmp_path / DEFAULT_POLICY.name


def test_tampered_weights_are_refused(tmp_path: Path) -> None:
    path = _copy_policy(tmp_path)
    weights = path.with_suffix(".pt")
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(FileFormatError,
                       match=r"room_dqn\.pt: does not match .*weights_sha256 differs"):
        load_room_policy(path)


def test_corrupt_weights_with_a_matching_checksum_are_refused(tmp_path: Path) -> None:
    path = _copy_policy(tmp_path)
    weights = path.with_suffix(".pt")
    weights.write_bytes(b"not a state dict" * 20_000)
    description = json.loads(path.read_text())
    description["weights_sha256"] = hashlib.sha256(weights.read_bytes()).hexdigest()
    path.write_text(json.dumps(description))
    with pytest.raises(FileFormatError,
                       match=r"room_dqn\.pt: not a (plain )?torch state dict"):
        load_room_policy(path)


@pytest.mark.parametrize("field, value, message", [
    ("algorithm", "SAC", "algorithm: expected 'DQN'"),
    ("action_space", {"type": "Discrete", "n": 5}, r"action_space\.n: expected 4"),
    ("skill", {"observation": "room-local-v0"}, "skill.observation: expected"),
])
def test_a_description_of_another_policy_is_refused(tmp_path: Path, field: str,
                                                    value: object, message: str) -> None:
    path = _copy_policy(tmp_path)
    description = json.loads(path.read_text())
    description[field] = value
    path.write_text(json.dumps(description))
    with pytest.raises(FileFormatError, match=f"^{path}: {message}"):
        load_room_policy(path)


def test_round_trip_keeps_every_q_value_and_never_overwrites(tmp_path: Path) -> None:
    torch.manual_seed(0)
    model = build(read_room_description(DEFAULT_POLICY))
    path = save_room_policy(model, tmp_path / "q.json", steps=10)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q.json", "q.pt"]
    views = np.stack([local_observation(RoomLayout.default(), _env_at("r6").get_snapshot(), d)
                      for d in Direction])
    before = LearnedRoomController(model).q_values(views)
    after = LearnedRoomController(load_room_policy(path)).q_values(views)
    assert np.array_equal(before, after)
    with pytest.raises(RefusingToOverwrite, match="already exist"):
        save_room_policy(model, path)
    assert read_room_description(path)["skill"]["steps"] == 10


# ---- the view and its frames -------------------------------------------------------------

def test_each_frame_turns_its_direction_east() -> None:
    for direction in Direction:
        assert ENV_ACTION[direction][RIGHT] == direction.value
        assert sorted(ENV_ACTION[direction]) == [0, 1, 2, 3]


@pytest.mark.parametrize("direction", list(Direction))
def test_the_view_shows_the_target_door_east_of_the_agent(direction: Direction) -> None:
    env = _env_at(FOUR_DOORS, held=frozenset({"red"}))
    view = local_observation(env.layout, env.get_snapshot(), direction).reshape(
        len(CHANNELS), GRID, GRID)
    door = CHANNELS.index("door_open")
    m = GRID // 2
    size = env.layout.room_size
    # from the centre the target door is (size // 2 + 1) cells east, in the agent's row
    assert view[door, m, m + size // 2 + 1] == 1.0
    assert view[CHANNELS.index("wall"), m, m] == 0.0


def test_rooms_of_unsupported_sizes_are_refused(controller: LearnedRoomController) -> None:
    env = RoomEnv(RoomLayout(rows=2, cols=2, room_size=9))
    env.reset(seed=0, options={"start": "r1"})
    with pytest.raises(InputError, match="room sizes 3..7"):
        controller(env, "r1", "r2")


def test_the_training_env_is_a_valid_gymnasium_env() -> None:
    check_env(RoomExitEnv(), skip_render_check=True)


# ---- walks -------------------------------------------------------------------------------

@pytest.mark.parametrize("direction", list(Direction))
def test_each_direction_enters_its_neighbour(controller: LearnedRoomController,
                                             direction: Direction) -> None:
    target = NEIGHBOURS[direction]
    layout = RoomLayout.default()
    for cell in layout.room_cells(FOUR_DOORS):
        env = _env_at(FOUR_DOORS, cell, held=frozenset({"red"}))
        result = controller(env, FOUR_DOORS, target)
        assert result.success, (cell, result.reason)
        assert env.room == target and env.pos == arrival_cell(layout, FOUR_DOORS, target)
        assert result.cells[0] == cell and result.cells[-1] == env.pos
        assert all(tuple(np.subtract(b, a)) in DELTAS
                   for a, b in zip(result.cells, result.cells[1:], strict=False))
        env = _env_at(FOUR_DOORS, cell, held=frozenset({"red"}))
        assert result.steps <= 1.1 * run_from_to(env, FOUR_DOORS, target).steps


def test_a_room_is_left_only_with_its_key(controller: LearnedRoomController) -> None:
    layout = RoomLayout.default()  # the red key lies in r14, at (3, 1)
    key = layout.key_cell("red")
    for cell in layout.room_cells("r14"):
        if cell == key:
            continue
        env = _env_at("r14", cell)
        result = controller(env, "r14", "r10")
        assert result.success, (cell, result.reason)
        assert "red" in env.held and key in result.cells
        assert result.cells.index(key) < len(result.cells) - 2  # before the door
        env = _env_at("r14", cell)
        assert result.steps <= 1.1 * run_from_to(env, "r14", "r10").steps


def test_a_wall_is_refused_without_moving(controller: LearnedRoomController) -> None:
    env = _env_at("r14")
    before = env.get_snapshot()
    result = controller(env, "r14", "r15")
    assert not result.success and result.steps == 0 and "wall" in result.reason
    assert env.get_snapshot() == before


def test_a_closed_lock_fails_at_the_step_limit_and_restores(
        controller: LearnedRoomController) -> None:
    env = _env_at(FOUR_DOORS, (9, 8))
    before = env.get_snapshot()
    result = controller(env, FOUR_DOORS, "r7")
    assert not result.success and "locked (red)" in result.reason
    assert result.steps == step_limit(env.layout.room_size)
    assert env.get_snapshot() == before


def test_impossible_requests_are_refused_like_the_shortest_path_controllers(
        controller: LearnedRoomController) -> None:
    env = _env_at(FOUR_DOORS)
    for source, target in ((FOUR_DOORS, "r16"), ("r5", "r1")):
        ours, theirs = controller(env, source, target), run_from_to(env, source, target)
        assert not ours.success and ours.steps == 0 and ours.reason == theirs.reason
    with pytest.raises(UnknownName, match="r99"):
        controller(env, FOUR_DOORS, "r99")


# ---- costs -------------------------------------------------------------------------------

def test_steps_from_value_inverts_the_discount() -> None:
    gamma = 0.9
    steps = np.arange(1, 30)
    np.testing.assert_allclose(steps_from_value(gamma ** (steps - 1), gamma, 100), steps)
    assert steps_from_value(np.array([0.0, -0.5]), gamma, 75).tolist() == [75.0, 75.0]


def test_costs_from_q_match_the_shortest_paths(controller: LearnedRoomController) -> None:
    layout = RoomLayout.default()
    queries, shortest = [], []
    for room, held in ((FOUR_DOORS, frozenset({"red"})), ("r14", frozenset())):
        for cell in layout.room_cells(room):
            if cell == layout.key_cell("red"):
                continue
            state = RoomSnapshot(cell, room, held, frozenset(), frozenset((room,)))
            for target in layout.grid_neighbours(room):
                if frozenset((room, target)) in layout.walls:
                    continue
                env = RoomEnv(layout)
                env.set_snapshot(state)
                queries.append((state, target))
                shortest.append(run_from_to(env, room, target).steps)
    costs = controller.expected_steps(layout, queries)
    assert np.all(np.abs(costs - np.array(shortest)) <= 0.2 * np.array(shortest))


def test_a_closed_lock_costs_far_more_than_an_open_door(
        controller: LearnedRoomController) -> None:
    """A planner never picks a ``FromTo`` whose precondition fails, so its cost need only
    be finite; it must not look cheap."""
    layout = RoomLayout.default()
    state = _env_at(FOUR_DOORS).get_snapshot()
    closed, *open_doors = controller.expected_steps(
        layout, [(state, target) for target in ("r7", "r2", "r10", "r5")])
    assert closed > 5 * max(open_doors)
    assert closed <= step_limit(layout.room_size)


def test_remembered_outcomes_replay_exactly_what_walking_does(
        controller: LearnedRoomController) -> None:
    """The memory of outcomes must be invisible: over random walks in several layouts,
    with visited sets that differ between the first attempt and its replay, every
    result and every end state is the one the policy reaches by walking."""
    import random

    from skills.room.evaluation import layout_pool

    rng = random.Random(3)
    layouts = [RoomLayout.default(), *layout_pool(3, seed=5, room_sizes=(5,))]
    replays = 0
    for lay in layouts:
        remembered, walked = RoomEnv(lay), RoomEnv(lay)
        for episode in range(40):
            remembered.reset(seed=episode)
            walked.reset(seed=episode)
            for _ in range(25):
                here = walked.room
                target = rng.choice(lay.grid_neighbours(here))
                replays += (type(remembered), remembered.pos, here, remembered.held,
                            remembered.get_snapshot().opened, target) in \
                    controller._outcomes.get(id(lay), (None, {}))[1]
                got = controller(remembered, here, target)
                want = controller.walk(walked, here, target)
                assert got == want
                assert remembered.get_snapshot() == walked.get_snapshot()
    assert replays > 500  # the memory was used, not only filled


def test_training_leaves_no_logger_folder_in_the_temp_directory(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SB3's default logger makes an empty ``SB3-<date>`` folder in the temp directory on
    every ``learn``; our models carry a logger without outputs instead."""
    import tempfile

    from skills.room.training import DqnSettings, train_room_controller

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    train_room_controller(steps=64, progress=False,
                          settings=dataclasses.replace(DqnSettings(), learning_starts=32))
    assert not list(tmp_path.glob("SB3-*"))
