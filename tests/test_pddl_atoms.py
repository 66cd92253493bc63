"""A PDDL problem's own atoms in instructions, its features, and plan files of any planner.

No planner runs here: these are the checks at the door of ``compile_instruction`` and
``map-plan`` (names as PDDL spells them, hyphens and 0-ary predicates, case ignored; what
is not classical planning named by its requirement; a plan file's bad line named).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ltl2pddl.compile.instruction import compile_instruction
from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import InputError
from ltl2pddl.io.pddl_reader import read_pddl_problem, read_pddl_text
from ltl2pddl.io.plan_files import PlanFileError, plan_text, read_plan_text
from ltl2pddl.io.up_problem import NotClassical, check_classical
from ltl2pddl.ltl import FormulaAtomError
from tests.pddl_problems import blocks_problem, domain_file, suite


@pytest.fixture(scope="module")
def blocks(tmp_path_factory: pytest.TempPathFactory) -> object:
    path = tmp_path_factory.mktemp("blocks") / "p.pddl"
    path.write_text(blocks_problem(3, 0).text, encoding="utf-8")
    return read_pddl_problem(domain_file("blocks"), path)


def test_hyphenated_and_zero_ary_atoms_are_read_ignoring_case(blocks: object) -> None:
    product = compile_instruction(blocks, "F(IN-HAND(B1) & F Hand-Empty())")  # type: ignore[arg-type]
    assert product.formula.atoms() == {Atom("in-hand", ("b1",)), Atom("hand-empty")}
    # the product reads the problem's own fluents: its sync actions test them
    sync = [a for a in product.problem.actions if a.name in product.compiled.bookkeeping]
    assert any("hand-empty" in str(a.preconditions) for a in sync)


@pytest.mark.parametrize(("formula", "named"), [
    ("F in-hand(b9)", "unknown object 'b9' (did you mean b3, b2, b1?)"),
    ("F in-hnd(b1)", "unknown predicate 'in-hnd' (did you mean in-hand"),
    ("F hand-empty(b1)", "hand-empty takes 0 argument(s)"),
])
def test_an_atom_the_problem_lacks_is_named_with_the_closest(blocks: object, formula: str,
                                                              named: str) -> None:
    with pytest.raises(FormulaAtomError, match=re.escape(named)):
        compile_instruction(blocks, formula)  # type: ignore[arg-type]


def test_the_problems_goal_is_kept_unless_dropped(blocks: object) -> None:
    kept = compile_instruction(blocks, "F hand-empty()")  # type: ignore[arg-type]
    dropped = compile_instruction(blocks, "F hand-empty()", keep_goal=False)  # type: ignore[arg-type]
    goals = [str(g) for g in kept.problem.goals]
    assert any("on(" in g for g in goals)
    assert not any("on(" in str(g) for g in dropped.problem.goals)
    assert blocks.goals  # type: ignore[attr-defined]  # the user's problem is untouched
    assert not any(a.name.startswith("sync") for a in blocks.actions)  # type: ignore[attr-defined]


def test_features_outside_classical_planning_are_named() -> None:
    domain = """(define (domain tank) (:requirements :strips :numeric-fluents)
      (:predicates (full)) (:functions (level))
      (:action fill :parameters () :precondition (< (level) 10)
         :effect (and (increase (level) 1) (full))))"""
    problem = read_pddl_text(domain, "(define (problem t) (:domain tank) (:init (= (level) 0))"
                             " (:goal (full)))")
    with pytest.raises(NotClassical, match=":numeric-fluents"):
        check_classical(problem)
    costs = read_pddl_text(domain_file("briefcase").read_text(), suite("briefcase")[0].text)
    assert check_classical(costs) is costs  # action costs from static functions are fine


def test_plan_files_are_read_with_named_errors(blocks: object, tmp_path: Path) -> None:
    text = "; from a planner\n0.000: (GRAB B1) [1.000]\n(lay-down b1)\n; cost = 2 (unit cost)\n"
    plan = read_plan_text(blocks, text, "plan")  # type: ignore[arg-type]
    assert [s.action.name for s in plan.actions] == ["grab", "lay-down"]
    assert plan_text(plan).splitlines()[:2] == ["(grab b1)", "(lay-down b1)"]
    with pytest.raises(PlanFileError, match=r"plan, line 2: unknown action 'lay-dwn' \(did you "
                                            r"mean lay-down"):
        read_plan_text(blocks, "(grab b1)\n(lay-dwn b1)\n", "plan")  # type: ignore[arg-type]
    with pytest.raises(PlanFileError, match=r"line 1: grab takes 1 argument\(s\) \(\?b\), got 2"):
        read_plan_text(blocks, "(grab b1 b2)\n", "plan")  # type: ignore[arg-type]
    with pytest.raises(PlanFileError, match=r"line 1: unknown object 'b7'"):
        read_plan_text(blocks, "(grab b7)\n", "plan")  # type: ignore[arg-type]
    with pytest.raises(PlanFileError, match=r"line 1: .* is not a plan step"):
        read_plan_text(blocks, "grab b1\n", "plan")  # type: ignore[arg-type]


def test_a_compiled_folder_of_another_version_or_none_is_refused(tmp_path: Path) -> None:
    import json

    from ltl2pddl.app.pddl_commands import TASK_SCHEMA, read_task
    from ltl2pddl.io.files import FileFormatError

    with pytest.raises(InputError, match="has no task.json: it is not a folder that `ltl2pddl "
                                         "compile` wrote"):
        read_task(tmp_path)
    (tmp_path / "task.json").write_text(json.dumps({"schema": TASK_SCHEMA, "version": 99}))
    with pytest.raises(FileFormatError, match="version 99; this ltl2pddl reads version 1"):
        read_task(tmp_path)
    (tmp_path / "task.json").write_text(json.dumps(
        {"schema": TASK_SCHEMA, "version": 1, "formula": None, "semantics": "ltlf",
         "encoding": "auto", "keep_goal": "yes", "actions": {}, "objects": {}}))
    with pytest.raises(FileFormatError, match="keep_goal: expected a boolean"):
        read_task(tmp_path)
    (tmp_path / "task.json").write_text("{not json")
    with pytest.raises(FileFormatError, match="not JSON"):
        read_task(tmp_path)
