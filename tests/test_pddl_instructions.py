"""Instructions on the tests' own PDDL domains: every plan valid, satisfying, and optimal.

For every domain of ``tests/pddl/`` (the five STRIPS ones and the ADL one with conditional
effects, quantified and disjunctive conditions and action costs), on generated problems,
five sampled tasks of each of the paper's three families are compiled with
``compile_instruction`` and solved by ``fast-downward-opt``, the first of each family by
``symk-opt`` too (``examples/check_pddl_instructions.py`` runs both on all 540 tasks of the
six problems of every domain; the suite keeps to its time). Each answer is
judged by what this file computes itself, not by the product: the plan replayed by UP's
simulator on the original problem must reach its goal, the formula must hold on its
trace by our LTLf evaluator (``ltl2pddl.ltl.trace``, no automaton), and the plan's cost must
equal the optimum of the exhaustive search over the explicit product of UP states and
automaton states (``tests/pddl_oracle.py``), which also confirms every "unsolvable".
"""

from __future__ import annotations

from pathlib import Path

import pytest
from unified_planning.shortcuts import SequentialSimulator

from ltl2pddl.app.bench.pddl_tasks import sample_pddl_tasks
from ltl2pddl.compile.instruction import compile_instruction
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.execution.pddl_plan import plan_instruction
from ltl2pddl.io.pddl_reader import read_pddl_problem
from ltl2pddl.ltl import FAMILIES, ltl_to_automaton
from ltl2pddl.ltl.trace import holds_on_trace
from tests.pddl_oracle import optimal_plan, plan_cost
from tests.pddl_problems import ALL_DOMAINS, domain_file, suite

pytestmark = pytest.mark.engines

TASKS_PER_FAMILY = 5
OPTIMAL = ("fast-downward-opt", "symk-opt")


def _labels(problem, plan, atoms):
    """The trace of ``plan`` on ``problem`` by UP's simulator, each state's true atoms."""
    fluents = {f.name: f for f in problem.fluents}
    expressions = [(a, fluents[a.predicate](*(problem.object(o) for o in a.args)))
                   for a in atoms]
    with SequentialSimulator(problem) as simulator:
        state = simulator.get_initial_state()
        labels = [frozenset(a for a, e in expressions if state.get_value(e).is_true())]
        for step in plan.actions:
            assert simulator.is_applicable(state, step.action, step.actual_parameters), step
            state = simulator.apply(state, step.action, step.actual_parameters)
            labels.append(frozenset(a for a, e in expressions if state.get_value(e).is_true()))
        assert simulator.is_goal(state), "the plan does not reach the problem's goal"
    return labels


@pytest.mark.parametrize("domain", ALL_DOMAINS)
def test_instructions_on_a_domain_are_solved_validly_and_optimally(domain: str,
                                                                   tmp_path: Path) -> None:
    problems = suite(domain)[:2]
    solved = unsolvable = 0
    for index, family in enumerate(FAMILIES):
        generated = problems[index % len(problems)]
        path = tmp_path / f"{generated.name}.pddl"
        path.write_text(generated.text, encoding="utf-8")
        problem = read_pddl_problem(domain_file(domain), path)
        tasks = sample_pddl_tasks(problem, family, TASKS_PER_FAMILY, seed=index)
        for number, task in enumerate(tasks):
            instruction = compile_instruction(problem, task.text)
            oracle = optimal_plan(problem, ltl_to_automaton(task.formula, semantics="cosafe"))
            engines = OPTIMAL if number == 0 else OPTIMAL[:1]
            answers = [plan_instruction(instruction, engine, timeout=120) for engine in engines]
            if oracle is None:
                assert {a.status for a in answers} == {PlanStatus.UNSOLVABLE}, task.text
                unsolvable += 1
                continue
            for answer in answers:
                assert answer.solved and answer.plan is not None, (task.text, answer.message)
                labels = _labels(problem, answer.plan, task.formula.atoms())
                assert holds_on_trace(task.formula, labels), (task.text, answer.planner)
                assert plan_cost(problem, answer.plan.actions) == oracle.cost, (
                    task.text, answer.planner, str(answer.plan))
            solved += 1
    assert solved + unsolvable == len(FAMILIES) * TASKS_PER_FAMILY
    assert solved >= TASKS_PER_FAMILY  # the sampler's tasks are mostly solvable
