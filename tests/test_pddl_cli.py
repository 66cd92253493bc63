"""``solve --pddl``, ``compile`` and ``map-plan`` on the tests' own PDDL files, as a user runs them.

The plans are judged outside the product: UP reads ``plan.txt`` back against the ORIGINAL
files, its simulator replays it there, and the optimum comes from the exhaustive search of
``tests/pddl_oracle.py``. The round trip runs Fast Downward's own driver (the one
``up-fast-downward`` ships) on the written files, as a user of any planner binary would.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

import pytest
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import SequentialSimulator

from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.io.model_file import save_model
from ltl2pddl.io.pddl_reader import read_pddl_problem
from ltl2pddl.io.up_problem import problem_atoms
from ltl2pddl.ltl import Formula, ltl_to_automaton, parse_formula
from ltl2pddl.ltl.trace import holds_on_trace
from tests.pddl_oracle import optimal_plan
from tests.pddl_problems import domain_file, transport_problem

pytestmark = pytest.mark.engines

TRANSPORT = domain_file("transport")
# truck1 to the hub, then to town1 (the problem's goal: every crate at its depot)
SEQUENCE = "F(PARKED(Truck1,hub) & F parked(truck1,town1))"


@pytest.fixture(scope="module")
def problem_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("transport") / "problem.pddl"
    path.write_text(transport_problem(4, 2, 0).text, encoding="utf-8")
    return path


def _formula(problem: object, text: str) -> Formula:
    """The formula with the problem's own spelling of its atoms (PDDL is case-insensitive)."""
    return parse_formula(text, problem_atoms(problem).universe, "cosafe",  # type: ignore[arg-type]
                         canonical=problem_atoms(problem).canonical)  # type: ignore[arg-type]


@functools.cache
def _optimum(problem_file: Path, text: str, keep_goal: bool = True) -> int | None:
    problem = read_pddl_problem(TRANSPORT, problem_file)
    formula = _formula(problem, text)
    solution = optimal_plan(problem, ltl_to_automaton(formula, semantics="cosafe"), keep_goal)
    return None if solution is None else solution.length


def _replayed(problem_file: Path, plan_file: Path, text: str, goal: bool = True) -> int:
    """Read the plan file against the original files, replay it, check goal and formula;
    its length."""
    problem = PDDLReader().parse_problem(str(TRANSPORT), str(problem_file))
    plan = PDDLReader().parse_plan(problem, str(plan_file))
    formula = _formula(problem, text)
    fluents = {f.name: f for f in problem.fluents}
    atoms = [(a, fluents[a.predicate](*(problem.object(o) for o in a.args)))
             for a in formula.atoms()]
    with SequentialSimulator(problem) as simulator:
        state = simulator.get_initial_state()
        labels = [frozenset(a for a, e in atoms if state.get_value(e).is_true())]
        for step in plan.actions:
            state = simulator.apply(state, step.action, step.actual_parameters)
            assert state is not None, f"{step} is not applicable"
            labels.append(frozenset(a for a, e in atoms if state.get_value(e).is_true()))
        assert simulator.is_goal(state) or not goal
    assert holds_on_trace(formula, labels)
    return len(plan.actions)


def test_solve_pddl_writes_an_optimal_plan_of_the_original_files(
        problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    code = main(["solve", "--pddl", str(TRANSPORT), str(problem_file), "--formula", SEQUENCE,
                 "--planner", "fast-downward-opt", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "valid on the original problem (UP's PlanValidator)" in printed
    assert "(drive truck1 hub town1)" in printed  # the plan, in the original actions
    assert _replayed(problem_file, out / "plan.txt", SEQUENCE) == _optimum(problem_file,
                                                                          SEQUENCE)
    again = main(["solve", "--pddl", str(TRANSPORT), str(problem_file), "--formula", SEQUENCE,
                  "--out", str(out)])
    assert again == 2 and "--force" in capsys.readouterr().err  # nothing overwritten


def test_no_goal_drops_the_problems_goal(problem_file: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["solve", "--pddl", str(TRANSPORT), str(problem_file), "--formula", SEQUENCE,
                 "--planner", "symk-opt", "--no-goal", "--out", str(tmp_path)])
    assert code == 0, capsys.readouterr().out
    length = _replayed(problem_file, tmp_path / "plan.txt", SEQUENCE, goal=False)
    assert length == _optimum(problem_file, SEQUENCE, keep_goal=False)
    assert length < _optimum(problem_file, SEQUENCE)  # the crates stay where they are


def test_an_impossible_instruction_is_proved_unsolvable(
        problem_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a truck carries one crate at a time
    text = "F(aboard(crate1,truck1) & aboard(crate2,truck1))"
    assert _optimum(problem_file, text) is None
    code = main(["solve", "--pddl", str(TRANSPORT), str(problem_file), "--formula", text,
                 "--planner", "fast-downward-opt"])
    assert code == 1
    assert "unsolvable" in capsys.readouterr().out


def _fast_downward() -> Path:
    import up_fast_downward

    return Path(up_fast_downward.__file__).parent / "downward" / "fast-downward.py"


def test_compile_then_fast_downwards_own_driver_then_map_plan(
        problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "compiled"
    assert main(["compile", "--pddl", str(TRANSPORT), str(problem_file), "--formula",
                 SEQUENCE, "--out", str(folder)]) == 0
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["domain.pddl", "original-domain.pddl", "original-problem.pddl",
                     "problem.pddl", "task.json"]
    plan = tmp_path / "sas_plan"
    run = subprocess.run([sys.executable, str(_fast_downward()), "--plan-file", str(plan),
                          "--alias", "seq-opt-lmcut", str(folder / "domain.pddl"),
                          str(folder / "problem.pddl")],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "; cost = " in plan.read_text()
    capsys.readouterr()
    assert main(["map-plan", str(folder), str(plan)]) == 0
    printed = capsys.readouterr().out
    mapped = tmp_path / "mapped.txt"
    mapped.write_text("\n".join(line for line in printed.splitlines()
                                if line.startswith(("(", ";"))) + "\n")
    assert _replayed(problem_file, mapped, SEQUENCE) == _optimum(problem_file, SEQUENCE)


def test_map_plan_names_the_bad_line_and_refuses_an_invalid_plan(
        problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "compiled"
    assert main(["compile", "--pddl", str(TRANSPORT), str(problem_file), "--formula",
                 SEQUENCE, "--out", str(folder)]) == 0
    plan = tmp_path / "plan"
    capsys.readouterr()
    plan.write_text("; a comment\n(drive truck1 town4 depot2)\n(drve truck1 depot2 hub)\n")
    assert main(["map-plan", str(folder), str(plan)]) == 2
    error = capsys.readouterr().err
    assert "line 3" in error and "'drve'" in error and "drive" in error
    plan.write_text("(drive truck1 town4)\n")
    assert main(["map-plan", str(folder), str(plan)]) == 2
    error = capsys.readouterr().err
    assert "line 1" in error and "takes 3 argument(s)" in error
    plan.write_text("(drive truck1 town1 hub)\n")  # truck1 is not in town1
    assert main(["map-plan", str(folder), str(plan)]) == 1
    assert "not a valid plan" in capsys.readouterr().out


@pytest.mark.parametrize(("formula", "named"), [
    ("F parked(truck9,hub)", "unknown object 'truck9'"),
    ("F parkd(truck1,hub)", "unknown predicate 'parkd' (did you mean parked"),
    ("F parked(truck1)", "parked takes 2 argument(s)"),
    ("F(parked(truck1,hub)", "expected ')'"),
])
def test_a_bad_formula_is_named_and_nothing_is_written(
        problem_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        formula: str, named: str) -> None:
    for command in (["solve", "--pddl", str(TRANSPORT), str(problem_file)],
                    ["compile", "--pddl", str(TRANSPORT), str(problem_file)]):
        out = tmp_path / command[0]
        assert main([*command, "--formula", formula, "--out", str(out)]) == 2
        assert named in capsys.readouterr().err
        assert not out.exists() or not any(out.iterdir())


NUMERIC = """(define (domain tank) (:requirements :strips :numeric-fluents)
  (:predicates (full))
  (:functions (level))
  (:action fill :parameters () :precondition (< (level) 10)
     :effect (and (increase (level) 1) (full))))"""
DURATIVE = """(define (domain slow) (:requirements :strips :durative-actions)
  (:predicates (done))
  (:durative-action work :parameters () :duration (= ?duration 2)
     :condition (at start (not (done))) :effect (at end (done))))"""


PROCESSES = """(define (domain heat) (:requirements :strips :time :numeric-fluents)
  (:predicates (on) (hot))
  (:functions (temp))
  (:action switch :parameters () :precondition (not (on)) :effect (on))
  (:process heating :parameters () :precondition (on) :effect (increase (temp) (* #t 1.0)))
  (:event boil :parameters () :precondition (> (temp) 100) :effect (hot)))"""


@pytest.mark.parametrize(("domain", "problem", "requirement"), [
    (NUMERIC, "(define (problem t) (:domain tank) (:init (= (level) 0)) (:goal (full)))",
     ":numeric-fluents"),
    (DURATIVE, "(define (problem s) (:domain slow) (:init) (:goal (done)))",
     ":durative-actions"),
    (PROCESSES, "(define (problem h) (:domain heat) (:init (= (temp) 0)) (:goal (hot)))",
     ":time (PDDL+ processes)"),
])
def test_features_outside_classical_planning_are_named_by_requirement(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], domain: str, problem: str,
        requirement: str) -> None:
    (tmp_path / "d.pddl").write_text(domain)
    (tmp_path / "p.pddl").write_text(problem)
    out = tmp_path / "out"
    assert main(["compile", "--pddl", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"),
                 "--formula", {"tank": "F full()", "slow": "F done()", "heat": "F hot()"}[
                     domain.split()[2].rstrip(")")],
                 "--out", str(out)]) == 2
    assert requirement in capsys.readouterr().err
    assert not out.exists()


def test_a_problem_of_another_domain_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], problem_file: Path) -> None:
    assert main(["solve", "--pddl", str(domain_file("porter")), str(problem_file),
                 "--formula", "F parked(truck1,hub)"]) == 2
    error = capsys.readouterr().err
    assert "is a problem of domain 'transport'" in error and "porter" in error


def test_compile_and_map_plan_work_on_a_learned_model(
        room_model: LearnedModel, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "model.json"
    save_model(room_model, model)
    folder = tmp_path / "compiled"
    assert main(["compile", "--model", str(model), "--domain", "room", "--formula",
                 "F(At(r3) & F At(r2))", "--out", str(folder)]) == 0
    # the learned rules' negated existentials become axioms, which LM-cut refuses; the
    # compile output says which search to use
    assert "astar(blind())" in capsys.readouterr().out
    plan = tmp_path / "sas_plan"
    run = subprocess.run([sys.executable, str(_fast_downward()), "--plan-file", str(plan),
                          str(folder / "domain.pddl"), str(folder / "problem.pddl"),
                          "--search", "astar(blind())"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300, env={**os.environ})
    assert run.returncode == 0, run.stdout[-2000:]
    assert main(["map-plan", str(folder), str(plan)]) == 0
    printed = capsys.readouterr().out
    assert "its trace satisfies the instruction" in printed
    assert "(fromto_" in printed  # the export names one action per learned rule
