"""Room executed by the learned controller: the world's default, its costs for planners,
and the command line (``--controller``, ``train-skill --domain room``, ``bench skills
--domain room``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from ltl2pddl.app.cli import main
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, UnknownName
from ltl2pddl.execution.plan import plan_task
from ltl2pddl.io.files import NoSuchFile
from ltl2pddl.io.model_file import save_model
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from skills.room import LearnedRoomController, RoomLayout, RoomWorld
from skills.room.controllers import run_from_to
from skills.room.costs import SCALE, learned_costs
from skills.room.learned import shared_controller
from skills.room.local_view import OBSERVATION_SIZE
from skills.room.policy_file import load_room_policy


def test_the_world_executes_with_the_shipped_policy_by_default() -> None:
    world = RoomWorld(RoomLayout.named("counterexample"))
    world.reset(seed=0)
    assert isinstance(world.controller, LearnedRoomController)
    assert world.controller is RoomWorld().controller  # loaded once per process
    result = world.execute(GroundAction("FromTo", ("r6", "r3")))
    assert result.success and world.last_result is not None
    assert world.last_result.cells[-1] in set(world.layout.room_cells("r3"))


def test_bfs_is_the_shortest_path_reference_and_names_are_checked() -> None:
    assert RoomWorld(controller="bfs").controller is run_from_to
    with pytest.raises(UnknownName, match="'dqn'.*learned, bfs"):
        RoomWorld(controller="dqn")
    with pytest.raises(InputError, match="policy file is for the learned controller"):
        RoomWorld(controller="bfs", policy="p.json")
    with pytest.raises(NoSuchFile, match="missing.json: no such policy file"):
        RoomWorld(policy="missing.json")  # named when the world is made, not at its first move
    big = RoomLayout(rows=2, cols=2, room_size=9)
    with pytest.raises(InputError, match="room sizes 3..7, got 9; use the bfs controller"):
        RoomWorld(big)
    assert RoomWorld(big, controller="bfs").layout.room_size == 9


def test_the_numpy_copy_acts_like_the_torch_network() -> None:
    """The controller acts through a NumPy copy of the Q-network (for speed): its values
    must be the network's."""
    controller = shared_controller()
    views = np.random.default_rng(0).integers(0, 2, (64, OBSERVATION_SIZE)).astype(np.float32)
    with torch.no_grad():
        expected = controller.model.q_net(torch.as_tensor(views)).numpy()
    assert np.allclose(controller.q_values(views), expected, atol=1e-5)


def test_a_failed_move_restores_the_world_with_the_learned_controller() -> None:
    world = RoomWorld(RoomLayout.named("counterexample"))
    world.reset(seed=0)
    to_r4 = [GroundAction("FromTo", ("r6", "r3")), GroundAction("FromTo", ("r3", "r2")),
             GroundAction("FromTo", ("r2", "r1"))]
    for action in to_r4:
        assert world.execute(action).success
    here = world.get_snapshot()
    locked = world.execute(GroundAction("FromTo", ("r1", "r4")))  # red lock, no key
    assert not locked.success and world.get_snapshot() == here
    assert world.last_result is not None and "locked (red)" in world.last_result.reason


# ---- costs -------------------------------------------------------------------------------

def _two_routes(key_room: str) -> RoomLayout:
    """r1 to r5 through r2 or through r4, two operators either way; the red key lies in a
    far corner of ``key_room``, so crossing that room means a detour to collect it.

        r1 ---- r2 ---- r3
        |       |       red
        r4 ---- r5 ---- r6
    """
    corner = {"r2": (0, 4), "r4": (4, 0)}[key_room]
    return RoomLayout(rows=2, cols=3, room_size=5, locks=(("r3", "r6", "red"),),
                      keys=(("red", key_room, corner),), start="r1", name=f"key-in-{key_room}")


@pytest.mark.engines  # Fast Downward's A*
@pytest.mark.parametrize("key_room, cheap_room", [("r2", "r4"), ("r4", "r2")])
def test_an_optimal_planner_takes_the_route_the_q_values_price_lower(
        room_model: LearnedModel, key_room: str, cheap_room: str) -> None:
    world = RoomWorld(_two_routes(key_room))
    init = world.reset(seed=0)
    cost = learned_costs(world, shared_controller())
    through_key = cost(GroundAction("FromTo", (key_room, "r5")))
    through_cheap = cost(GroundAction("FromTo", (cheap_room, "r5")))
    assert through_key > through_cheap + 3 * SCALE  # the detour is several steps
    automaton = ltl_to_automaton(parse_formula("F At(r5)", world.universe))
    unit = plan_task(room_model, compile_product(room_model, world.universe, init, automaton),
                     "fast-downward-opt")
    priced = plan_task(room_model, compile_product(room_model, world.universe, init,
                                                   automaton, costs=cost), "fast-downward-opt")
    assert unit.solved and priced.solved and len(unit.actions) == len(priced.actions) == 2
    assert priced.actions == (GroundAction("FromTo", ("r1", cheap_room)),
                              GroundAction("FromTo", (cheap_room, "r5")))
    # and the world agrees: walked with the learned controller, the cheap route is shorter
    steps = {}
    for room in (key_room, cheap_room):
        world.reset(seed=0)
        results = [world.execute(GroundAction("FromTo", pair))
                   for pair in (("r1", room), (room, "r5"))]
        assert all(r.success for r in results)
        steps[room] = sum(r.cost for r in results)
    assert steps[cheap_room] < steps[key_room]


def test_costs_price_locks_as_open_and_refuse_foreign_actions() -> None:
    """A lock is priced as if open (the model's preconditions decide whether it can be
    passed); walls and non-neighbours get the step limit, other actions no cost at all."""
    world = RoomWorld(RoomLayout.named("counterexample"))
    world.reset(seed=0)
    cost = learned_costs(world, shared_controller())
    lock, door = cost(GroundAction("FromTo", ("r1", "r4"))), cost(GroundAction(
        "FromTo", ("r1", "r2")))
    assert abs(lock - door) < 2 * SCALE
    wall, far = cost(GroundAction("FromTo", ("r4", "r5"))), cost(GroundAction(
        "FromTo", ("r1", "r9")))
    assert wall == far > 5 * lock
    with pytest.raises(UnknownName, match="not a FromTo grounding"):
        cost(GroundAction("Pick", ("r1",)))


# ---- the command line --------------------------------------------------------------------

def test_a_controller_of_another_domain_is_refused(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["learn", "--domain", "room", "--controller", "ik", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--controller ik: room's operators are executed by learned or bfs" in err
    assert not any(tmp_path.iterdir())


def test_learn_with_either_controller_gives_the_same_data(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The learned controller succeeds exactly where the shortest paths do, so the
    symbolic data, and the rules, are the same (only the steps differ: a failed attempt at a
    closed lock walks until the step limit)."""
    datasets = []
    for controller in ("learned", "bfs"):
        out = tmp_path / controller
        assert main(["learn", "--domain", "room", "--trajectories", "5", "--controller",
                     controller, "--out", str(out), "--quiet"]) == 0
        assert f"{controller} controller" in capsys.readouterr().out
        data = Dataset.load(out / "dataset.jsonl")
        # (state, action, next state) of each step, without its cost in steps
        datasets.append([[(t.state, t.action, t.next_state) for t in trajectory]
                         for trajectory in data.trajectories])
    assert datasets[0] == datasets[1]


def test_train_skill_room_saves_a_policy_the_world_runs_with(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "room.json"
    assert main(["train-skill", "--domain", "room", "--steps", "10000", "--skill-trials",
                 "30", "--out", str(out), "--quiet"]) in (0, 1)  # 10k steps: barely trained
    printed = capsys.readouterr().out
    assert "passable: " in printed and "blocked: 30 attempts" in printed
    assert {p.name for p in tmp_path.iterdir()} == {"room.json", "room.pt"}
    assert load_room_policy(out).gamma == 0.9
    description = json.loads(out.read_text())
    assert description["skill"]["steps"] == 10000 and "success_rate" in description["skill"]
    assert main(["train-skill", "--domain", "room", "--steps", "10000", "--out",
                 str(out)]) == 2  # never overwritten without --force
    assert "already exist" in capsys.readouterr().err
    world = RoomWorld(RoomLayout.named("counterexample"), policy=out)
    world.reset(seed=0)
    assert world.controller is not shared_controller()


def test_train_skill_room_needs_enough_steps(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train-skill", "--domain", "room", "--steps", "5000"]) == 2
    assert "at least 10000" in capsys.readouterr().err


def test_a_room_policy_argument_is_checked_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "p.zip").write_bytes(b"PK")
    assert main(["learn", "--domain", "room", "--policy", str(tmp_path / "p.zip"),
                 "--out", str(tmp_path / "o")]) == 2
    assert "a Room policy is a description (.json)" in capsys.readouterr().err
    assert main(["learn", "--domain", "room", "--policy", str(tmp_path / "none.json"),
                 "--out", str(tmp_path / "o")]) == 2
    assert "train-skill --domain room" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bench_skills_room_prints_and_writes_the_acceptance_figures(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "skills", "--domain", "room", "--trials", "60", "--blocked", "60",
                 "--key-trials", "10", "--layouts", "3", "--out", str(tmp_path),
                 "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "60/60 entered the target room" in printed
    assert "0 reported as successes, 0 not restored" in printed
    table = (tmp_path / "room_skills.md").read_text()
    assert table.startswith("| controller |") and "| learned | 60/60 (100.0%)" in table
    assert main(["bench", "skills", "--domain", "room", "--blocks", "4", "--out",
                 str(tmp_path)]) == 2
    assert "--blocks is for --domain blocks" in capsys.readouterr().err
    assert main(["bench", "skills", "--key-trials", "5", "--out", str(tmp_path)]) == 2
    assert "--key-trials and --layouts are for --domain room" in capsys.readouterr().err


def test_key_trials_start_with_a_key_to_collect() -> None:
    """Keys lie in few random states; the benchmark's key trials all have one."""
    from skills.room.evaluation import evaluate_controller

    report = evaluate_controller(shared_controller(), 30, 0, seed=1, layouts=3,
                                 with_keys=True)
    assert report.key_trials == report.trials == 30 and report.key_successes >= 29
    assert report.mean_shortest > 6  # the detour over the key


COUNTER = "F(At(r3) & F(At(r2) & F(At(r1) & F At(r4))))"


@pytest.mark.engines
def test_run_on_the_counterexample_with_the_learned_controller_and_its_costs(
        room_model: LearnedModel, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = save_model(room_model, tmp_path / "model.json")
    args = ["run", "--domain", "room", "--layout", "counterexample", "--model", str(model),
            "--formula", COUNTER, "--planner", "symk-opt", "--quiet"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "edge costs: the Room controller's Q-values" in out
    assert "instruction satisfied on the world's labels after 8 operators" in out
    assert main([*args, "--controller", "bfs", "--costs", "unit"]) == 0
    out = capsys.readouterr().out
    assert "edge costs: unit" in out and "satisfied on the world's labels after 8" in out


@pytest.mark.engines
def test_solve_executes_with_the_controller_asked_for(
        room_model: LearnedModel, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = save_model(room_model, tmp_path / "model.json")
    for controller in ("learned", "bfs"):
        assert main(["solve", "--model", str(model), "--layout", "counterexample",
                     "--formula", COUNTER, "--execute", "--controller", controller]) == 0
        assert "formula satisfied on the observed labels" in capsys.readouterr().out
    assert main(["solve", "--model", str(model), "--formula", COUNTER, "--execute",
                 "--controller", "ik"]) == 2
    assert "--controller ik: room's operators are executed by learned or bfs" in \
        capsys.readouterr().err
