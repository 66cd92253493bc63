"""The exhaustive-search oracle (tests/pddl_oracle.py) and the feature domain (briefcase).

The oracle is what the LTL-on-any-PDDL compilation is checked against, so it is checked
here on its own: on tiny problems whose optimal plans are worked out by hand in the
comments, on one problem of each test domain against its own invariants, and (tier
``engines``) against Fast Downward and SymK on the goal alone.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
from unified_planning.model import Problem
from unified_planning.model.metrics import MinimizeSequentialPlanLength
from unified_planning.shortcuts import (
    Compiler,
    OneshotPlanner,
    SequentialSimulator,
    get_environment,
)

from ltl2pddl.io.pddl_reader import read_pddl_problem
from ltl2pddl.ltl.automaton import GUARD_TRUE, Automaton, ltl_to_automaton
from ltl2pddl.ltl.samplers import sample_tasks
from tests.pddl_oracle import (
    Cost,
    StateLimitExceeded,
    changeable_atoms,
    has_action_costs,
    optimal_cost,
    optimal_plan,
    plan_cost,
    trace_labels,
)
from tests.pddl_problems import (
    ALL_DOMAINS,
    DOMAINS,
    FEATURE_DOMAINS,
    SUITES,
    ProblemFiles,
    domain_file,
    suite,
)

get_environment().credits_stream = None

#: Accepts every trace: with keep_goal, the oracle then solves the classical problem.
ANYTHING = Automaton(states=(0,), initial=0, accepting=frozenset({0}),
                     edges=((0, GUARD_TRUE, 0),), semantics="cosafe")


def _read(tmp_path: Path, domain: str, text: str) -> Problem:
    path = tmp_path / "problem.pddl"
    path.write_text(text, encoding="utf-8")
    return read_pddl_problem(domain_file(domain), path)


# ------------------------------------------------------------- hand-checked problems

#: Three cells in a row, the robot at the left end, the goal the right end; the second
#: passage is a door whose key lies at ``key_cell``.
CORRIDOR = """(define (problem corridor) (:domain doors)
  (:objects cell0 cell1 cell2 - cell key1 - key)
  (:init (at cell0) (link cell0 cell1) (link cell1 cell0)
         (door cell1 cell2 key1) (door cell2 cell1 key1) (locked key1) (key-at key1 {key_cell}))
  (:goal (at cell2)))
"""


@pytest.fixture
def corridor(tmp_path: Path) -> Problem:
    """The corridor with the key at the start, where it can be taken at once."""
    return _read(tmp_path, "doors", CORRIDOR.format(key_cell="cell0"))


def test_goal_alone_is_the_classical_optimum(corridor: Problem) -> None:
    # take(key1, cell0), walk(cell0, cell1), unlock(key1, cell1, cell2), pass(cell1, cell2)
    solution = optimal_plan(corridor, ANYTHING)
    assert solution is not None
    assert solution.cost == solution.length == 4
    assert [a.action.name for a in solution.plan] == ["take", "walk", "unlock", "pass"]


def test_keep_goal_changes_the_optimum(corridor: Problem) -> None:
    there_and_back = ltl_to_automaton("F(at(cell2) & F at(cell0))")
    # Without the goal: 4 actions to cell2 (as above), then pass back and walk: 6.
    assert optimal_cost(corridor, there_and_back, keep_goal=False) == 6
    # With it the trace must end at cell2 again: 2 more (walk, pass; the door stays open).
    assert optimal_cost(corridor, there_and_back, keep_goal=True) == 8


def test_unsolvable_instruction_is_proved_none(corridor: Problem) -> None:
    # Every way to cell2 goes through cell1.
    assert optimal_plan(corridor, ltl_to_automaton("!at(cell1) U at(cell2)")) is None


def test_unreachable_goal_is_proved_none(tmp_path: Path) -> None:
    # The key lies behind its own door, so cell2 cannot be reached at all.
    problem = _read(tmp_path, "doors", CORRIDOR.format(key_cell="cell2"))
    assert optimal_plan(problem, ANYTHING) is None
    assert optimal_cost(problem, ltl_to_automaton("F at(cell1)"), keep_goal=False) == 1


def test_the_initial_state_is_read_first(corridor: Problem) -> None:
    # LTLf positions: 0 is the initial state. It satisfies at(cell0) with the empty plan,
    # and no plan can make position 0 satisfy at(cell1).
    assert optimal_cost(corridor, ltl_to_automaton("at(cell0)", "ltlf"), keep_goal=False) == 0
    assert optimal_plan(corridor, ltl_to_automaton("at(cell1)", "ltlf"), keep_goal=False) is None
    # Position 2 at cell1: take the key, then walk (walk, walk back ends at cell0).
    assert optimal_cost(corridor, ltl_to_automaton("X X at(cell1)", "ltlf"),
                        keep_goal=False) == 2


def test_states_beyond_the_limit_are_an_error(corridor: Problem) -> None:
    with pytest.raises(StateLimitExceeded):
        optimal_plan(corridor, ANYTHING, max_states=3)
    with pytest.raises(StateLimitExceeded):
        changeable_atoms(corridor, max_states=3)


def test_unknown_atoms_are_an_error(corridor: Problem) -> None:
    with pytest.raises(ValueError, match="no object"):
        optimal_plan(corridor, ltl_to_automaton("F at(cell9)"))
    with pytest.raises(ValueError, match="no fluent"):
        optimal_plan(corridor, ltl_to_automaton("F At(cell1)"))


def test_changeable_atoms_leave_out_what_never_becomes_false(corridor: Problem) -> None:
    # carries(key1) is never deleted; link/door are static; key-at(key1, c) for another
    # cell than cell0 is deleted by `take` but never true. What remains can be undone.
    assert [str(a) for a in changeable_atoms(corridor)] == [
        "at(cell0)", "at(cell1)", "at(cell2)", "key-at(key1,cell0)", "locked(key1)",
    ]


# ------------------------------------------------------------------- with costs

#: The briefcase at home, locked; the book at home, the key at the office; home, office
#: and shop on a grid at (0,0), (3,0), (3,2).
ERRAND = """(define (problem errand) (:domain briefcase)
  (:objects office shop - place book - item key1 - key)
  (:init (at briefcase {case_at}) (at book {case_at}) (at key1 office) {extra} (locked)
    (= (distance home home) 0) (= (distance home office) 3) (= (distance home shop) 5)
    (= (distance office home) 3) (= (distance office office) 0) (= (distance office shop) 2)
    (= (distance shop home) 5) (= (distance shop office) 2) (= (distance shop shop) 0)
    (= (total-cost) 0))
  (:goal (and (at book shop) {goal}))
  (:metric minimize (total-cost)))
"""


def test_cheapest_plan_under_action_costs(tmp_path: Path) -> None:
    problem = _read(tmp_path, "briefcase", ERRAND.format(case_at="home", extra="",
                                                         goal="(locked)"))
    assert has_action_costs(problem)
    # unlock at home (the spare key), pack, the trip (5 either way), lock: 1+1+5+1.
    solution = optimal_plan(problem, ANYTHING)
    assert solution is not None and solution.cost == 8 and solution.length == 4
    assert plan_cost(problem, solution.plan) == 8
    by_name = [("unlock", ("home",)), ("pack", ("book", "home")), ("move", ("home", "shop")),
               ("lock", ())]
    assert plan_cost(problem, by_name) == 8
    with pytest.raises(ValueError, match="not applicable"):
        plan_cost(problem, [("pack", ("book", "home"))])  # still locked
    # The book must pass the office and the key reach home: home-office-home-shop is
    # 3+3+5, and unlock, pack book, pack key, unpack key (no key may be locked in), lock.
    errand = ltl_to_automaton("F(at(book,office) & F at(key1,home))")
    solution = optimal_plan(problem, errand)
    assert solution is not None and solution.cost == 16
    assert errand.accepts(trace_labels(problem, solution.plan, errand.atoms))
    # Without the goal the trip ends at home with the key: 1+1+3+1+3.
    assert optimal_cost(problem, errand, keep_goal=False) == 9


def test_a_key_locked_inside_does_not_open_the_briefcase(tmp_path: Path) -> None:
    # At the office, locked, the key inside: the existential needs a key *lying* there,
    # so it goes home (3) to unlock (1), back (3), packs (1) and goes to the shop (2).
    problem = _read(tmp_path, "briefcase",
                    ERRAND.format(case_at="office", extra="(in key1)", goal=""))
    assert optimal_cost(problem, ANYTHING) == 10
    # Lying beside it instead, the key opens it on the spot: unlock, pack, trip = 4.
    lying = _read(tmp_path, "briefcase", ERRAND.format(case_at="office", extra="", goal=""))
    assert optimal_cost(lying, ANYTHING) == 4


# ----------------------------------------------------------- one problem per domain


def _check_solution(problem: Problem, automaton: Automaton, keep_goal: bool) -> Cost | None:
    """The oracle's answer, with its plan replayed through UP's simulator: accepted by the
    automaton, at the goal when it must be, and as cheap as claimed."""
    solution = optimal_plan(problem, automaton, keep_goal=keep_goal)
    if solution is None:
        return None
    assert automaton.accepts(trace_labels(problem, solution.plan, automaton.atoms))
    assert plan_cost(problem, solution.plan) == solution.cost
    if keep_goal:
        simulator = SequentialSimulator(problem)
        state = simulator.get_initial_state()
        for instance in solution.plan:
            state = simulator.apply(state, instance)
        assert simulator.is_goal(state)
    return solution.cost


@pytest.mark.slow
@pytest.mark.parametrize("domain", ALL_DOMAINS)
def test_sampled_instructions_on_each_domain(domain: str, pddl_files: ProblemFiles) -> None:
    problem = pddl_files.read(domain, 0)
    atoms = changeable_atoms(problem)
    goal_only = _check_solution(problem, ANYTHING, keep_goal=True)
    assert goal_only is not None and goal_only > 0  # solvable, not solved initially
    solved = 0
    for task in sample_tasks("sequential", atoms, 3, seed=1):
        automaton = ltl_to_automaton(task.formula)
        free = _check_solution(problem, automaton, keep_goal=False)
        kept = _check_solution(problem, automaton, keep_goal=True)
        if kept is not None:
            solved += 1
            assert free is not None and free <= kept and goal_only <= kept
    assert solved, f"no sampled instruction is satisfiable on {problem.name}"


# ------------------------------------------------------------------ the feature domain

ADL_FEATURES = {
    "HIERARCHICAL_TYPING", "NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS",
    "EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS", "EQUALITIES", "CONDITIONAL_EFFECTS",
    "FORALL_EFFECTS", "ACTIONS_COST", "STATIC_FLUENTS_IN_ACTIONS_COST",
}


def test_feature_domains_are_kept_apart() -> None:
    assert set(FEATURE_DOMAINS).isdisjoint(DOMAINS) and set(FEATURE_DOMAINS).isdisjoint(SUITES)
    assert ALL_DOMAINS == DOMAINS + FEATURE_DOMAINS
    with pytest.raises(ValueError, match="briefcase"):
        domain_file("suitcase")


def test_briefcase_suite_reads_with_its_features(pddl_files: ProblemFiles) -> None:
    problems = suite("briefcase")
    assert len(problems) == 6 and len({p.name for p in problems}) == 6
    sizes = [len(pddl_files.read("briefcase", i).all_objects) for i in range(6)]
    assert sizes == sorted(sizes)
    for index in range(6):
        problem = pddl_files.read("briefcase", index)
        assert set(problem.kind.features) >= ADL_FEATURES
        assert {o.name for o in problem.all_objects} >= {"home", "briefcase"}  # constants
        simulator = SequentialSimulator(problem)
        assert not simulator.is_goal(simulator.get_initial_state())


def _optimal_fd_cost(problem: Problem) -> Cost:
    """Fast Downward's optimal cost. Its LM-cut refuses axioms (FD's translation of a
    universal precondition) and conditional effects, so those are compiled away first
    by UP, one compiler at a time (UP 1.3's pipeline fails in the quantifier remover's
    resulting_problem_kind)."""
    compiled, back = problem, []
    for name, kind in (("up_quantifiers_remover", CompilationKind.QUANTIFIERS_REMOVING),
                       ("up_conditional_effects_remover",
                        CompilationKind.CONDITIONAL_EFFECTS_REMOVING)):
        with Compiler(name=name) as compiler:
            result = compiler.compile(compiled, kind)
        compiled = result.problem
        back.append(result.map_back_action_instance)
    with OneshotPlanner(name="fast-downward-opt") as planner:
        answer = planner.solve(compiled)
    assert answer.status == PlanGenerationResultStatus.SOLVED_OPTIMALLY, answer.status
    plan = answer.plan
    for mapping in reversed(back):
        plan = plan.replace_action_instances(mapping)
    return plan_cost(problem, plan.actions)


def _optimal_symk_cost(problem: Problem) -> Cost:
    with OneshotPlanner(name="symk-opt") as planner:
        answer = planner.solve(problem)
    assert answer.status == PlanGenerationResultStatus.SOLVED_OPTIMALLY, answer.status
    return plan_cost(problem, answer.plan.actions)


@pytest.mark.engines
@pytest.mark.filterwarnings("ignore:We cannot establish whether")
def test_briefcase_optima_agree(pddl_files: ProblemFiles) -> None:
    for index in range(6):
        problem = pddl_files.read("briefcase", index)
        fd, symk = _optimal_fd_cost(problem), _optimal_symk_cost(problem)
        assert fd == symk, problem.name
        if index < 3:  # the oracle is slow beyond
            assert optimal_cost(problem, ANYTHING) == fd, problem.name


@pytest.mark.engines
@pytest.mark.parametrize("domain", DOMAINS)
def test_goal_only_oracle_matches_fast_downward(domain: str, pddl_files: ProblemFiles) -> None:
    problem = pddl_files.read(domain, 0).clone()
    # Without a metric UP reports FD's optimal plans as merely satisficing.
    problem.add_quality_metric(MinimizeSequentialPlanLength())
    with OneshotPlanner(name="fast-downward-opt") as planner:
        answer = planner.solve(problem)
    assert answer.status == PlanGenerationResultStatus.SOLVED_OPTIMALLY
    assert optimal_cost(problem, ANYTHING) == len(answer.plan.actions)
