"""LTL instructions compiled into the learned domain and solved by unified-planning engines."""

from __future__ import annotations

from pathlib import Path

import pddl
import pytest
from unified_planning.io import PDDLReader

from ltl2pddl.app.bench.taskcheck import ALL_ENGINES, check_tasks
from ltl2pddl.app.cli import main
from ltl2pddl.backends.local import LocalBackend
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import solve
from ltl2pddl.execution.replay import execute, replay
from ltl2pddl.io.model_file import save_model
from ltl2pddl.io.pddl_writer import write_pddl
from ltl2pddl.io.plans import plan_from_pddl_text, plan_to_ground_actions
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from ltl2pddl.ltl.samplers import FAMILIES, sample_tasks
from skills.room import RoomLayout, RoomWorld

COUNTER = "F(Visited(r3) & F(Visited(r2) & F(Visited(r1) & F Visited(r4))))"


def counterexample_world() -> RoomWorld:
    return RoomWorld(RoomLayout.named("counterexample"))


@pytest.mark.engines
@pytest.mark.parametrize("engine", ["symk-opt", "fast-downward-opt"])
def test_counterexample_fetches_the_key_and_is_shortest(
    room_model: LearnedModel, engine: str
) -> None:
    """The instruction never mentions the key in r8; the plan fetches it, is as short as
    BFS over the explicit product, and satisfies the formula when executed in Room."""
    world = counterexample_world()
    init = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(COUNTER, world.universe))
    bfs = shortest_plan(room_model, world.universe, init, automaton)
    assert bfs.plan is not None
    product = compile_product(room_model, world.universe, init, automaton)
    result = solve(product.problem, engine, timeout=60)
    assert result.solved
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert len(plan) == len(bfs.plan)
    assert replay(room_model, world.universe, init, automaton, plan).accepted
    rooms_left = [a.args[0] for a in plan]
    assert "r8" in rooms_left and rooms_left.index("r8") < len(plan) - 1  # key before r4
    run = execute(world, automaton, plan, seed=0)
    assert run.accepted, run.failure
    assert len(run.states) == len(plan) + 1  # every step succeeded in the world


@pytest.mark.engines
def test_every_engine_answers_sampled_tasks_correctly(room_model: LearnedModel) -> None:
    """Two tasks of each family, a job per task on two worker processes (as ``bench
    engines --workers 2`` runs them)."""
    world = RoomWorld()
    init = world.reset(seed=0)
    atoms = [Atom("Visited", (f"r{i}",)) for i in range(1, 17)]
    tasks = [t for family in FAMILIES for t in sample_tasks(family, atoms, 2, seed=7)]
    outcomes = check_tasks(room_model, world.universe, init, tasks, ALL_ENGINES,
                           backend=LocalBackend(2))
    assert len(outcomes) == 2 * len(FAMILIES) * len(ALL_ENGINES)
    assert [o.task for o in outcomes[::len(ALL_ENGINES)]] == [t.text for t in tasks]
    bad = [o for o in outcomes if not o.ok]
    assert not bad, bad


@pytest.mark.engines
def test_ltlf_constraint_shapes_the_plan_and_can_make_it_impossible(
    room_model: LearnedModel,
) -> None:
    world = counterexample_world()
    init = world.reset(seed=0)
    plans = {}
    avoid5, avoid8 = "F Visited(r4) & G !Visited(r5)", "F Visited(r4) & G !Visited(r8)"
    for text in ("F Visited(r4)", avoid5, avoid8):
        automaton = ltl_to_automaton(parse_formula(text, world.universe, semantics="ltlf"),
                                     semantics="ltlf")
        product = compile_product(room_model, world.universe, init, automaton)
        result = solve(product.problem, "fast-downward-opt", timeout=60)
        bfs = shortest_plan(room_model, world.universe, init, automaton)
        if result.solved:
            plans[text] = plan_to_ground_actions(product.exported, result.plan)
            assert bfs.plan is not None and len(bfs.plan) == len(plans[text])
        else:
            assert result.status == "unsolvable" and bfs.plan is None
            plans[text] = None
    avoid = plans[avoid5]
    assert avoid is not None and all("r5" not in a.args for a in avoid)
    assert len(avoid) > len(plans["F Visited(r4)"] or [])
    assert plans[avoid8] is None  # the key lies in r8


@pytest.mark.engines
def test_product_files_are_plain_pddl_for_any_planner(
    room_model: LearnedModel, tmp_path: Path
) -> None:
    world = counterexample_world()
    init = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(COUNTER, world.universe))
    product = compile_product(room_model, world.universe, init, automaton)
    domain, problem_file = write_pddl(product.exported, tmp_path / "d.pddl", tmp_path / "p.pddl")
    pddl.parse_domain(domain)
    pddl.parse_problem(problem_file)
    problem = PDDLReader().parse_problem(str(domain), str(problem_file))
    result = solve(problem, "pyperplan", timeout=60)
    assert result.solved
    text = "\n".join(
        f"({a.action.name} {' '.join(p.object().name for p in a.actual_parameters)})"
        for a in result.plan.actions
    )
    plan = plan_from_pddl_text(product.exported, text)
    assert all(a.operator == "FromTo" for a in plan)  # sync actions are dropped
    assert replay(room_model, world.universe, init, automaton, plan).accepted


@pytest.fixture(scope="module")
def model_file(room_model: LearnedModel, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("model") / "model.json"
    save_model(room_model, path)
    return path


@pytest.mark.parametrize(
    ("formula", "message"),
    [
        ("F(Visited(r3) &", "position 15"),
        ("F Visitd(r3)", "unknown predicate 'Visitd' (did you mean Visited?)"),
        ("F Visited(r33)", "unknown object 'r33'"),
        ("F Visited(r3,r4)", "Visited takes 1 argument"),
        ("F Visited(r4) & G !Visited(r6)", "`G !Visited(r6)`"),
    ],
)
def test_solve_names_what_is_wrong(
    model_file: Path, formula: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["solve", "--model", str(model_file), "--formula", formula]) == 2
    err = capsys.readouterr().err
    assert message in err
    if "G !" in formula:
        assert "--semantics ltlf" in err


def test_solve_rejects_unknown_planner(model_file: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--model", str(model_file), "--formula", "F Visited(r2)",
                 "--planner", "lama"]) == 2
    assert "unknown planner 'lama'; choose one of fast-downward" in capsys.readouterr().err


@pytest.mark.engines
def test_solve_session_writes_product_and_plan(
    model_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["solve", "--model", str(model_file), "--layout", "counterexample",
                 "--formula", COUNTER, "--planner", "symk-opt", "--out", str(tmp_path),
                 "--execute"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "formula satisfied on the observed labels" in out and "(accepting)" in out
    steps = (tmp_path / "plan.txt").read_text().splitlines()  # PDDL names, sync steps too
    assert steps and all(s.startswith(("(fromto", "(sync-")) for s in steps[:-1])
    assert (tmp_path / "domain.pddl").exists() and (tmp_path / "problem.pddl").exists()
