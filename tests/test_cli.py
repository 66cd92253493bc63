"""`ltl2pddl learn` end to end: files a user can hand to any planner, and a plan that works."""

from __future__ import annotations

from pathlib import Path

import pddl
import pytest
from unified_planning.io import PDDLReader

from ltl2pddl.app.cli import main
from ltl2pddl.core.symbols import Atom, GroundAction
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.engines.solve import solve
from ltl2pddl.io.model_file import load_model
from ltl2pddl.io.pddl_reader import goal_atoms_from_up
from skills.room import RoomWorld


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("learn")
    code = main(["learn", "--domain", "room", "--trajectories", "50", "--seed", "0",
                 "--out", str(out), "--quiet"])
    assert code == 0
    return out


@pytest.mark.slow
def test_learn_writes_every_output(learned: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("dataset.jsonl", "model.json", "domain.pddl", "problem.pddl", "rules.txt"):
        assert (learned / name).stat().st_size > 0, name
    model = load_model(learned / "model.json")
    assert len(Dataset.load(learned / "dataset.jsonl")) == 5000
    rules = (learned / "rules.txt").read_text()
    assert rules.strip() == model.format_rules()
    assert "FromTo(X,Y): pre At(X), Lock(X,Y,C), HasKey(C);" in rules


@pytest.mark.engines
def test_exported_files_parse_and_solve_and_the_plan_runs(learned: Path) -> None:
    domain, problem_file = learned / "domain.pddl", learned / "problem.pddl"
    pddl.parse_domain(domain)
    pddl.parse_problem(problem_file)
    problem = PDDLReader().parse_problem(str(domain), str(problem_file))
    result = solve(problem, "fast-downward", timeout=60)
    assert result.solved
    # Read the plan back the way a user would: PDDL action names are the rule names.
    model = load_model(learned / "model.json")
    by_action = {rule.name.lower(): rule for rule in model.rules}
    world = RoomWorld()
    state = world.reset(seed=0)
    (goal,) = goal_atoms_from_up(problem)  # read back from PDDL: names are lower case
    assert goal.predicate == "visited"
    target = Atom("Visited", goal.args)
    for step in result.plan.actions:
        rule = by_action[step.action.name]
        args = tuple(p.object().name for p in step.actual_parameters)[: rule.arity]
        outcome = world.execute(GroundAction(rule.operator, args))
        assert outcome.success, f"{rule.operator}{args} failed in the Room world"
        assert outcome.state == model.predict(state, GroundAction(rule.operator, args),
                                              world.universe)
        state = outcome.state
    assert target in state
    assert any(a.predicate == "HasKey" for a in state), "the goal lies behind a lock"


@pytest.mark.slow
def test_learn_refuses_to_overwrite(learned: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = (learned / "model.json").read_text()
    assert main(["learn", "--out", str(learned), "--quiet"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert (learned / "model.json").read_text() == before


def test_bad_goal_is_named_before_any_work(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["learn", "--goal", "Visitd(r3)", "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "unknown predicate 'Visitd'" in err and "did you mean Visited" in err
    assert not any(tmp_path.iterdir())
