"""Plans on a learned domain, checked in the true one: the measure of a learned model's
safety that the learning tests share."""

from __future__ import annotations

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.engines.solve import solve, validate_plan
from ltl2pddl.io.pddl_reader import goal_atoms_from_up, initial_state_from_up, universe_from_up
from ltl2pddl.io.pddl_writer import model_to_up_problem
from ltl2pddl.io.plans import plan_to_ground_actions, up_plan_from_ground_actions
from tests.pddl_problems import ProblemFiles


def plans_found_valid(model: LearnedModel, files: ProblemFiles, domain: str,
                      problems: int = 6) -> tuple[int, int]:
    """(found, valid on the true domain) over ``domain``'s first ``problems`` problems,
    Fast Downward on the learned domain, 60 s each."""
    found = valid = 0
    for i in range(problems):
        problem = files.read(domain, i)
        exported = model_to_up_problem(model, universe_from_up(problem),
                                       initial_state_from_up(problem),
                                       goal_atoms_from_up(problem))
        result = solve(exported.problem, "fast-downward", timeout=60)
        if result.solved:
            found += 1
            plan = plan_to_ground_actions(exported, result.plan)
            valid += validate_plan(problem, up_plan_from_ground_actions(problem, plan))[0]
    return found, valid
