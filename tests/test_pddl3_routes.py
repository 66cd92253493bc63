"""PDDL3 constraints through our automata against UP's own ``TrajectoryConstraintsRemover``.

On the generated problems of ``tests/pddl_constraints.py`` (at least 20, over four domains,
some unsolvable), both routes plan with optimal Fast Downward: they must agree on which
problems have plans, our plans must never be longer than UP's, and every plan of ours,
mapped back to the original problem and replayed there by UP's simulator, must keep every
constraint (checked by the LTLf evaluator on the trace, and by UP's validator for the goal).

Then the plugin: after ``ltl2pddl.up.register()``, UP's ``Compiler(name="ltl2pddl")`` does
the remover's job, and ``OneshotPlanner`` solves its result.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from unified_planning.shortcuts import (
    CompilationKind,
    Compiler,
    OneshotPlanner,
    PlanValidator,
    SequentialSimulator,
)

from ltl2pddl.compile.constraints import constraints_formula
from ltl2pddl.compile.instruction import compile_instruction
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.execution.pddl_plan import plan_instruction
from ltl2pddl.io.pddl_reader import read_pddl_problem
from ltl2pddl.ltl.trace import holds_on_trace
from tests.pddl_constraints import constraint_problems, up_route

pytestmark = pytest.mark.engines

CASES = constraint_problems(seed=0)


def _read(case: Any, folder: Path) -> Any:
    path = folder / f"{case.name}.pddl"
    path.write_text(case.text, encoding="utf-8")
    return read_pddl_problem(case.domain_file, path)


def _keeps_constraints(problem: Any, plan: Any) -> bool:
    """Replay ``plan`` on ``problem`` (UP's simulator), reach its goal, and check the
    constraints' formula on the trace's labels."""
    formula = constraints_formula(problem)
    assert formula is not None
    fluents = {f.name: f for f in problem.fluents}
    atoms = [(a, fluents[a.predicate](*(problem.object(o) for o in a.args)))
             for a in formula.atoms()]
    bare = problem.clone()
    bare.clear_trajectory_constraints()
    with SequentialSimulator(bare) as simulator:
        state = simulator.get_initial_state()
        labels = [frozenset(a for a, e in atoms if state.get_value(e).is_true())]
        for step in plan.actions:
            state = simulator.apply(state, step.action, step.actual_parameters)
            assert state is not None, step
            labels.append(frozenset(a for a, e in atoms if state.get_value(e).is_true()))
        assert simulator.is_goal(state)
    return holds_on_trace(formula, labels)


def test_our_route_and_ups_remover_agree_and_ours_is_never_longer(tmp_path: Path) -> None:
    assert len(CASES) >= 20
    solved = proved = 0
    for case in CASES:
        problem = _read(case, tmp_path)
        theirs = up_route(problem)
        instruction = compile_instruction(problem, None)
        assert instruction.semantics == "ltlf"
        ours = plan_instruction(instruction, "fast-downward-opt", timeout=120)
        if theirs is None:
            assert ours.status is PlanStatus.UNSOLVABLE, (case.name, ours.message)
            proved += 1
            continue
        assert ours.solved and ours.plan is not None, (case.name, ours.message)
        assert ours.check is not None and ours.check.constraints_checked
        assert len(ours.plan.actions) <= len(theirs.actions), case.name
        assert _keeps_constraints(problem, ours.plan), case.name
        assert _keeps_constraints(problem, theirs), case.name  # UP's too, for fairness
        solved += 1
    assert solved >= 5 and proved >= 4


def test_the_ltl2pddl_compiler_replaces_ups_remover_in_a_up_pipeline(tmp_path: Path) -> None:
    import ltl2pddl.up

    ltl2pddl.up.register()
    case = next(c for c in CASES if not c.contradictory and up_route(_read(c, tmp_path)))
    problem = _read(case, tmp_path)
    kind = CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING
    with Compiler(name="ltl2pddl", problem_kind=problem.kind, compilation_kind=kind) as compiler:
        result = compiler.compile(problem, kind)
    assert not result.problem.trajectory_constraints
    with OneshotPlanner(name="fast-downward-opt") as planner:
        answer = planner.solve(result.problem, timeout=60)
    assert answer.plan is not None, answer.status
    plan = answer.plan.replace_action_instances(result.map_back_action_instance)
    assert all(step.action in problem.actions for step in plan.actions)
    assert _keeps_constraints(problem, plan)
    bare = problem.clone()
    bare.clear_trajectory_constraints()
    with PlanValidator(problem_kind=bare.kind) as validator:
        assert validator.validate(bare, plan).status.name == "VALID"
    # an LTL formula instead, as the engine's parameter, and our value iteration as planner
    text = "F " + str(next(iter(sorted(constraints_formula(problem).atoms()))))
    with Compiler(name="ltl2pddl", problem_kind=problem.kind, compilation_kind=kind,
                  params={"formula": text}) as compiler:
        with_formula = compiler.compile(problem, kind)
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        answer = planner.solve(with_formula.problem, timeout=60)
    assert answer.plan is not None, answer.status
    assert _keeps_constraints(
        problem, answer.plan.replace_action_instances(with_formula.map_back_action_instance))
