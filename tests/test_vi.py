"""Value iteration over the product MDP (the paper's planner) and its unified-planning engine."""

from __future__ import annotations

import math
import subprocess
import sys
from typing import Any

import pytest
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.io import PDDLReader, PDDLWriter
from unified_planning.shortcuts import OneshotPlanner

from learners import learn_model
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction, State
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines import registry
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import quiet_up, solve, validate_plan
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.engines.vi.engine import ValueIterationPlanner, register
from ltl2pddl.engines.vi.mdp import VIResult, value_iteration
from ltl2pddl.execution.replay import replay
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import Automaton, Semantics, ltl_to_automaton, parse_formula
from ltl2pddl.ltl.samplers import sample_tasks
from skills.room import RoomLayout, RoomWorld
from tests.worlds import Corridor

COUNTER = "F(Visited(r3) & F(Visited(r2) & F(Visited(r1) & F Visited(r4))))"
AVOID_KEY = "F Visited(r4) & G !Visited(r8)"


@pytest.fixture(scope="module", autouse=True)
def _engine() -> None:
    quiet_up()
    register()


def counterexample() -> tuple[RoomWorld, State]:
    world = RoomWorld(RoomLayout.named("counterexample"))
    return world, world.reset(seed=0)


def automaton_for(text: str, world: RoomWorld, semantics: Semantics = "cosafe") -> Automaton:
    return ltl_to_automaton(parse_formula(text, world.universe, semantics=semantics),
                            semantics=semantics)


# ----------------------------------------------------------------- deterministic Room model


def test_counterexample_plan_is_as_short_as_bfs_and_replays(room_model: LearnedModel) -> None:
    world, init = counterexample()
    automaton = automaton_for(COUNTER, world)
    bfs = shortest_plan(room_model, world.universe, init, automaton)
    result = value_iteration(room_model, world.universe, init, automaton)
    assert result.status is PlanStatus.SOLVED, result.message
    assert bfs.plan is not None and result.plan is not None
    assert len(result.plan) == len(bfs.plan) == result.value
    assert result.success_probability == 1.0 and result.converged
    assert replay(room_model, world.universe, init, automaton, result.plan).accepted
    rooms_left = [a.args[0] for a in result.plan]
    assert "r8" in rooms_left  # the key the instruction never mentions
    # The policy is closed under its own successors: execution can go on from anywhere.
    assert result.start is not None
    q, state = result.start[0], init  # the world's whole states: the policy projects them
    for action in result.plan:
        assert result.policy[(q, state)] == action
        state = room_model.predict(state, action, world.universe)
        q = automaton.step(q, frozenset(state))
    assert q in automaton.accepting
    assert result.success_within(len(result.plan)) == 1.0
    assert result.success_within(len(result.plan) - 1) == 0.0


def test_sampled_tasks_agree_with_bfs(room_model: LearnedModel) -> None:
    world, init = counterexample()
    atoms = [Atom("Visited", (f"r{i}",)) for i in range(1, 10)]
    for task in sample_tasks("sequential", atoms, 3, seed=3):
        automaton = ltl_to_automaton(task.formula)
        bfs = shortest_plan(room_model, world.universe, init, automaton)
        result = value_iteration(room_model, world.universe, init, automaton)
        if bfs.plan is None:
            assert result.status is PlanStatus.UNSOLVABLE, task
        else:
            assert result.plan is not None and len(result.plan) == len(bfs.plan), task


def test_action_costs_choose_a_cheaper_longer_route(room_model: LearnedModel) -> None:
    world, init = counterexample()
    automaton = automaton_for("F Visited(r2)", world)
    expensive = {GroundAction("FromTo", ("r6", "r3")), GroundAction("FromTo", ("r6", "r5"))}
    result = value_iteration(room_model, world.universe, init, automaton,
                             costs=lambda a: 10.0 if a in expensive else 1.0)
    assert result.solved and result.plan is not None
    assert [a.args for a in result.plan] == [("r6", "r9"), ("r9", "r8"), ("r8", "r5"),
                                             ("r5", "r2")]
    assert result.value == 4.0
    assert replay(room_model, world.universe, init, automaton, result.plan).accepted


def test_impossible_ltlf_task_is_unsolvable(room_model: LearnedModel) -> None:
    world, init = counterexample()
    automaton = automaton_for(AVOID_KEY, world, semantics="ltlf")
    result = value_iteration(room_model, world.universe, init, automaton)
    assert result.status is PlanStatus.UNSOLVABLE
    assert result.plan is None and result.policy == {} and math.isinf(result.value)
    assert result.success_probability == 0.0
    assert "cannot be satisfied" in result.message


def test_state_limit_and_timeout_stop_cleanly(room_model: LearnedModel) -> None:
    world, init = counterexample()
    automaton = automaton_for(COUNTER, world)
    small = value_iteration(room_model, world.universe, init, automaton, state_limit=50)
    assert small.status is PlanStatus.TOO_LARGE and small.plan is None
    assert "state_limit=50" in small.message
    assert 0 < small.expanded <= 50
    late = value_iteration(room_model, world.universe, init, automaton, timeout=0.0)
    assert late.status is PlanStatus.TIMEOUT and late.plan is None


# ----------------------------------------------------------------- stochastic worlds


def rollouts(world: Corridor, automaton: Automaton, result: VIResult, runs: int,
             horizon: int) -> tuple[float, float]:
    """Execute the policy in the real world; success rate and mean cost until absorption."""
    successes, total = 0, 0.0
    for _ in range(runs):
        state = world.reset()
        q = automaton.step(automaton.initial, frozenset(state))
        for _ in range(horizon):
            if q in automaton.accepting:
                successes += 1
                break
            action = result.policy.get((q, state))
            if action is None:  # the task has failed: no policy from here
                break
            outcome = world.execute(action)
            total += outcome.cost
            state = outcome.state
            q = automaton.step(q, frozenset(state))
        else:
            successes += q in automaton.accepting
    return successes / runs, total / runs


def within(estimate: float, expected: float, sd: float, runs: int, slack: float) -> bool:
    """Four standard errors, plus ``slack`` for the learned probabilities' own error."""
    return abs(estimate - expected) <= 4 * sd / math.sqrt(runs) + slack


def test_slippery_policy_costs_what_value_iteration_says() -> None:
    world = Corridor(move=0.8, seed=1)
    model = learn_model(collect_dataset(world, 40, 100, seed=1), progress=False)
    automaton = ltl_to_automaton(parse_formula("F(At(c5) & F At(c1))", world.universe))
    result = value_iteration(model, world.universe, world.reset(), automaton)
    assert result.solved and result.success_probability == 1.0, result.message
    (rule,) = model.rules
    p = rule.outcomes[0].probability
    assert result.value == pytest.approx(8 / p, rel=1e-6)  # 8 steps, each retried until it works
    assert result.plan is not None and len(result.plan) == 8
    runs, horizon = 2000, 200
    rate, cost = rollouts(Corridor(move=0.8, seed=7), automaton, result, runs, horizon)
    assert rate == 1.0
    sd = math.sqrt(8 * (1 - 0.8)) / 0.8  # eight geometric waits
    assert within(cost, result.value, sd, runs, slack=0.05 * result.value), (cost, result.value)
    assert result.success_within(horizon) == pytest.approx(1.0, abs=1e-9)


def test_risky_policy_succeeds_as_often_as_computed() -> None:
    world = Corridor(move=0.7, lose=0.1, seed=1)
    model = learn_model(collect_dataset(world, 60, 60, seed=1), progress=False)
    (rule,) = model.rules
    assert len(rule.outcomes) == 2  # moving and getting lost are one stochastic rule
    automaton = ltl_to_automaton(parse_formula("F At(c5)", world.universe))
    result = value_iteration(model, world.universe, world.reset(), automaton)
    assert result.solved, result.message
    p_move, p_lose = sorted((o.probability for o in rule.outcomes), reverse=True)
    assert result.success_probability == pytest.approx((p_move / (p_move + p_lose)) ** 4,
                                                       abs=1e-6)
    assert 0.4 < result.success_probability < 0.8
    runs, horizon = 3000, 60
    bounded = result.success_within(horizon)
    assert bounded == pytest.approx(result.success_probability, abs=1e-6)
    rate, cost = rollouts(Corridor(move=0.7, lose=0.1, seed=11), automaton, result, runs,
                          horizon)
    sd = math.sqrt(bounded * (1 - bounded))
    assert within(rate, bounded, sd, runs, slack=0.03), (rate, bounded)
    assert within(cost, result.value, 3.0, runs, slack=0.1 * result.value), (cost, result.value)


def test_stochastic_models_refuse_zero_costs() -> None:
    world = Corridor(move=0.8, seed=1)
    model = learn_model(collect_dataset(world, 20, 50, seed=1), progress=False)
    automaton = ltl_to_automaton(parse_formula("F At(c3)", world.universe))
    with pytest.raises(ValueError, match="positive action costs"):
        value_iteration(model, world.universe, world.reset(), automaton, costs=lambda a: 0.0)


# ----------------------------------------------------------------- the unified-planning engine


def test_engine_solves_the_compiled_product_optimally(room_model: LearnedModel) -> None:
    world, init = counterexample()
    automaton = automaton_for(COUNTER, world)
    bfs = shortest_plan(room_model, world.universe, init, automaton)
    assert bfs.plan is not None
    product = compile_product(room_model, world.universe, init, automaton)
    assert ValueIterationPlanner.supports(product.problem.kind)
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        result = planner.solve(product.problem, timeout=30)
    assert result.status == Status.SOLVED_OPTIMALLY
    ok, reason = validate_plan(product.problem, result.plan)
    assert ok, reason
    assert len(result.plan.actions) == 2 * len(bfs.plan)  # a sync action after every move
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert len(plan) == len(bfs.plan)
    assert replay(room_model, world.universe, init, automaton, plan).accepted


def test_eight_blocks_are_solved_within_the_limit_the_whole_space_exceeds(
        blocks_model: LearnedModel) -> None:
    """The planner benchmark's 8-block tower: millions of product states are reachable,
    but only those cheaper than the optimum are explored, and the plan is as short as BFS's
    over the explicit product; ``exhaustive`` (the paper's algorithm as written) stops at
    the same state limit."""
    from skills.blocks import BlocksWorld

    blocks = BlocksWorld(8)
    init = blocks.reset(seed=8)
    formula = parse_formula("F(On(yellow,green) & F(On(pink,yellow) & F On(blue,pink)))",
                            blocks.universe)
    automaton = ltl_to_automaton(formula)
    bfs = shortest_plan(blocks_model, blocks.universe, init, automaton)
    assert bfs.plan is not None
    product = compile_product(blocks_model, blocks.universe, init, automaton)
    with OneshotPlanner(name="ltl2pddl-vi", params={"state_limit": 100_000}) as planner:
        result = planner.solve(product.problem, timeout=60)
    assert result.status == Status.SOLVED_OPTIMALLY, result.log_messages[0].message
    assert "cheaper than the optimum" in result.log_messages[0].message
    assert validate_plan(product.problem, result.plan)[0]
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert len(plan) == len(bfs.plan)
    assert replay(blocks_model, blocks.universe, init, automaton, plan).accepted
    with OneshotPlanner(name="ltl2pddl-vi",
                        params={"state_limit": 100_000, "exhaustive": True}) as planner:
        result = planner.solve(product.problem, timeout=60)
    assert result.status == Status.MEMOUT
    assert "state_limit=100000" in result.log_messages[0].message


def test_engine_reads_the_product_back_from_pddl(room_model: LearnedModel) -> None:
    """What ``planning.solve`` would hand it: the product as PDDL text, parsed again."""
    world, init = counterexample()
    automaton = automaton_for(COUNTER, world)
    product = compile_product(room_model, world.universe, init, automaton)
    writer = PDDLWriter(product.problem)
    problem = PDDLReader().parse_problem_string(writer.get_domain(), writer.get_problem())
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        result = planner.solve(problem, timeout=30)
    assert result.status == Status.SOLVED_OPTIMALLY
    assert validate_plan(problem, result.plan)[0]
    assert int(result.metrics["plan_cost"]) == len(result.plan.actions)


def test_engine_proves_unsolvable_and_reports_the_state_limit(room_model: LearnedModel) -> None:
    world, init = counterexample()
    automaton = automaton_for(AVOID_KEY, world, semantics="ltlf")
    product = compile_product(room_model, world.universe, init, automaton)
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        assert planner.solve(product.problem).status == Status.UNSOLVABLE_PROVEN
    automaton = automaton_for(COUNTER, world)
    product = compile_product(room_model, world.universe, init, automaton)
    with OneshotPlanner(name="ltl2pddl-vi", params={"state_limit": 40}) as planner:
        result = planner.solve(product.problem)
    assert result.status == Status.MEMOUT and result.plan is None
    assert "state_limit=40" in result.log_messages[0].message
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        assert planner.solve(product.problem, timeout=0.0).status == Status.TIMEOUT


COST_DOMAIN = """
(define (domain costs)
 (:requirements :strips :typing :negative-preconditions :disjunctive-preconditions :equality
  :existential-preconditions :universal-preconditions :conditional-effects :action-costs)
 (:types node)
 (:predicates (at ?n - node) (edge ?a ?b - node) (seen ?n - node) (flag))
 (:functions (total-cost) - number)
 (:action toggle :parameters ()
  :precondition (and)
  :effect (and (when (flag) (not (flag))) (when (not (flag)) (flag)) (increase (total-cost) 0)))
 (:action walk :parameters (?a ?b - node)
  :precondition (and (at ?a) (or (edge ?a ?b) (edge ?b ?a)) (not (= ?a ?b)))
  :effect (and (not (at ?a)) (at ?b) (when (not (seen ?b)) (seen ?b)) (increase (total-cost) 1)))
 (:action leap :parameters (?a ?b - node)
  :precondition (and (at ?a) (exists (?c - node) (and (edge ?a ?c) (edge ?c ?b))))
  :effect (and (not (at ?a)) (at ?b) (seen ?b) (increase (total-cost) 5)))
)
"""
COST_PROBLEM = """
(define (problem costs-1) (:domain costs)
 (:objects n1 n2 n3 n4 n5 - node)
 (:init (at n1) (seen n1) (edge n1 n2) (edge n2 n3) (edge n3 n4) (edge n4 n5)
        (= (total-cost) 0))
 (:goal (and (at n5) (forall (?n - node) (or (seen ?n) (= ?n n3)))))
 (:metric minimize (total-cost)))
"""


def test_engine_minimises_action_costs_not_length() -> None:
    """Two leaps (cost 10) would do in 2 steps but skip n2 and n4; four walks cost 4, and the
    zero-cost toggle makes cost ties that must not trap the plan in a loop."""
    problem = PDDLReader().parse_problem_string(COST_DOMAIN, COST_PROBLEM)
    assert ValueIterationPlanner.supports(problem.kind)
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        result = planner.solve(problem)
    assert result.status == Status.SOLVED_OPTIMALLY
    assert validate_plan(problem, result.plan)[0]
    assert result.metrics["plan_cost"] == "4"
    assert [a.action.name for a in result.plan.actions] == ["walk"] * 4


@pytest.mark.engines
def test_engine_minimises_the_products_cost_functions(room_model: LearnedModel) -> None:
    """Priced operators become static functions (``cost-FromTo(?x1, ?x2)``) in the product,
    as ``ltl2pddl run --costs critic`` writes them; UP's class says the engine reads them,
    and the plan through ``solve`` (PDDL text, another process) takes the cheaper detour
    that ``test_action_costs_choose_a_cheaper_longer_route`` finds in the model."""
    world, init = counterexample()
    automaton = automaton_for("F Visited(r2)", world)
    expensive = {GroundAction("FromTo", ("r6", "r3")), GroundAction("FromTo", ("r6", "r5"))}
    product = compile_product(room_model, world.universe, init, automaton,
                              costs=lambda a: 10.0 if a in expensive else 1.0)
    assert registry.takes_action_costs("ltl2pddl-vi")
    assert ValueIterationPlanner.supports(product.problem.kind)
    result = solve(product.problem, "ltl2pddl-vi", timeout=30)
    assert result.solved and result.optimal, result.message
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert [a.args for a in plan] == [("r6", "r9"), ("r9", "r8"), ("r8", "r5"), ("r5", "r2")]


@pytest.mark.engines  # forks a planner call
def test_engine_runs_in_a_planner_call_of_its_own(room_model: LearnedModel) -> None:
    """``forked.run`` answers for our engine once it is registered, which is all ``solve``
    needs besides the registry's row; the plan comes back in the problem's own names."""
    from ltl2pddl.engines import forked

    world, init = counterexample()
    product = compile_product(room_model, world.universe, init, automaton_for(COUNTER, world))
    reply = forked.run(product.problem, {"engine": "ltl2pddl-vi", "timeout": 30}, 30, None)
    assert reply["status"] == PlanStatus.SOLVED and reply["optimal"]
    assert reply["compilations"] == []
    assert len(reply["plan"]) == 16
    names = {a.name for a in product.problem.actions}
    assert {name for name, _ in reply["plan"]} <= names


@pytest.mark.engines  # the memory-limited call forks
def test_solve_runs_value_iteration_in_process_unless_memory_is_limited(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch) -> None:
    """Value iteration keeps its own limits (a deadline, a state limit), so ``solve`` runs
    it here, without a process of its own; a memory limit needs the child's rlimit."""
    from ltl2pddl.engines import forked

    world, init = counterexample()
    product = compile_product(room_model, world.universe, init, automaton_for(COUNTER, world))
    started: list[float] = []
    real_run = forked.run

    def counting(*args: object, **kwargs: object) -> object:
        started.append(1.0)
        return real_run(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(forked, "run", counting)
    here = solve(product.problem, "ltl2pddl-vi", timeout=60)
    assert here.solved and len(here.plan.actions) == 16 and not started  # type: ignore[union-attr]
    assert solve(product.problem, "ltl2pddl-vi", timeout=1e-3).status is PlanStatus.TIMEOUT
    limited = solve(product.problem, "ltl2pddl-vi", timeout=60, memory_mb=4096)
    assert limited.solved and started == [1.0]
    # Both routes read the problem itself, not its PDDL text: the same plan, made of the
    # caller's own actions.
    assert here.plan is not None and limited.plan is not None
    assert [str(a) for a in here.plan.actions] == [str(a) for a in limited.plan.actions]
    for plan in (here.plan, limited.plan):
        assert all(a.action is product.problem.action(a.action.name) for a in plan.actions)
    assert [registry.engine(n).in_process for n in registry.names()].count(True) == 1
    # Both routes hand back what the engine measured: the states and how fast.
    for result in (here, limited):
        assert int(result.metrics["expanded_states"]) > len(result.plan.actions)  # type: ignore[union-attr]
        assert float(result.metrics["states_per_second"]) > 0


def test_the_planner_benchmark_reads_off_the_states_value_iteration_explored(
        room_model: LearnedModel) -> None:
    """The benchmark's reading names value iteration's exploration rate, from the
    engine's own figures, where it solved."""
    from ltl2pddl.app.bench import planners as bench

    records = bench.run_comparison(bench.room_instances(room_model, (3, 4), 0),
                                   ["ltl2pddl-vi"], timeout=60, memory_mb=None)
    assert all(r.status == PlanStatus.SOLVED and r.valid for r in records)
    assert all(r.states and r.states_per_second for r in records)
    text = bench.reading(records)
    rates = sorted(r.states_per_second for r in records if r.states_per_second)
    assert (f"- ltl2pddl-vi explored {rates[1]:,.0f} product states per second (median over "
            f"2 solved instances; {rates[0]:,.0f}-{rates[1]:,.0f}), at most "
            f"{max(r.states or 0 for r in records):,} states") in text


def test_engine_module_stays_out_of_the_core_import() -> None:
    code = ("import sys, ltl2pddl, ltl2pddl.engines.vi.mdp, ltl2pddl.engines.registry; "
            "print('ltl2pddl.engines.vi.engine' in sys.modules, "
            "'unified_planning' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False False"


# ----------------------------------------------------------------- grounding by templates

WEIGHTED_PROBLEM = """
(define (problem weighted-1) (:domain weighted)
 (:objects n1 n2 n3 - node)
 (:init (at n1) (edge n1 n2) (edge n2 n3) (edge n1 n3)
        (= (w n1) 1) (= (w n2) 1) (= (w n3) 7) (= (total-cost) 0))
 (:goal (at n3)) (:metric minimize (total-cost)))
"""
WEIGHTED_DOMAIN = """
(define (domain weighted) (:requirements :strips :typing :action-costs)
 (:types node) (:predicates (at ?n - node) (edge ?a ?b - node))
 (:functions (w ?n - node) - number (total-cost) - number)
 (:action walk :parameters (?a ?b - node) :precondition (and (at ?a) (edge ?a ?b))
  :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (+ (w ?a) (w ?b))))))
"""


def _grounding_summary(task: Any) -> list[tuple[Any, ...]]:
    return [(a.action.name, tuple(str(p) for p in a.parameters), a.positive.bit_count(),
             a.negative.bit_count(), a.add.bit_count(), a.delete.bit_count(), len(a.dynamic),
             a.cost) for a in task.actions]


def _problems(room_model: LearnedModel) -> list[Any]:
    world, init = counterexample()
    problems = [PDDLReader().parse_problem_string(COST_DOMAIN, COST_PROBLEM)]
    for family in ("sequential", "or_sequential", "recursive"):
        for task in sample_tasks(family, [Atom("At", (f"r{i}",)) for i in range(1, 9)], 2, 4):
            automaton = ltl_to_automaton(task.formula)
            problems.append(compile_product(room_model, world.universe, init, automaton).problem)
    return problems


def test_templates_ground_every_action_as_ups_grounder_does(room_model: LearnedModel) -> None:
    """The same groundings, in the same order, with the same literals, effects and costs,
    and the same reachable states: on products (existential preconditions, action costs)
    and on a domain with disjunctions, equality, quantifiers and conditional effects."""
    from ltl2pddl.engines.vi.engine import _explore, _ground_with_up
    from ltl2pddl.engines.vi.lifted import ground_lifted

    for problem in _problems(room_model):
        by_up, by_templates = _ground_with_up(problem, None), ground_lifted(problem, None)
        assert _grounding_summary(by_templates) == _grounding_summary(by_up)
        assert (_explore(by_templates, 10**6, None).n_states
                == _explore(by_up, 10**6, None).n_states)
        # What the engine grounds: only what the delete relaxation reaches, a subset with
        # the same reachable states (Room's moves between rooms no door or lock joins go).
        reachable = ground_lifted(problem, None, reachable_only=True)
        kept = _grounding_summary(reachable)
        assert set(kept) <= set(_grounding_summary(by_templates))
        if problem.name != "costs-1":  # the small domain has nothing to drop
            assert len(reachable.actions) < len(by_templates.actions)
        assert (_explore(reachable, 10**6, None).n_states
                == _explore(by_templates, 10**6, None).n_states)


def test_fluents_nothing_reads_are_projected_away_at_the_same_cost(
        room_model: LearnedModel) -> None:
    """Room's ``Visited`` is set by every move and read by no precondition of the learned
    model nor by the task (over ``At``): dropping it must merge states, never change the
    optimal cost."""
    from ltl2pddl.engines.vi.engine import _explore
    from ltl2pddl.engines.vi.lifted import ground_lifted
    from ltl2pddl.engines.vi.mdp import solve_mdp

    for problem in _problems(room_model)[1:]:
        full = ground_lifted(problem, None)
        small = full.relevant()
        whole, merged = _explore(full, 10**6, None), _explore(small, 10**6, None)
        assert merged.n_states < whole.n_states
        assert solve_mdp(merged).value[0] == solve_mdp(whole).value[0]


def test_costs_the_templates_do_not_compile_fall_back_to_ups_grounder() -> None:
    """``w(a) + w(b)`` is not a constant or a static function: UP's grounder folds it, and
    the plan is still the cheapest (n1-n2-n3 costs 2 + 8 = 10, the direct edge 8)."""
    from ltl2pddl.engines.vi.lifted import Unsupported, ground_lifted

    problem = PDDLReader().parse_problem_string(WEIGHTED_DOMAIN, WEIGHTED_PROBLEM)
    with pytest.raises(Unsupported, match="cost"):
        ground_lifted(problem, None)
    with OneshotPlanner(name="ltl2pddl-vi") as planner:
        result = planner.solve(problem)
    assert result.status == Status.SOLVED_OPTIMALLY
    assert result.metrics["plan_cost"] == "8"
    assert [str(a) for a in result.plan.actions] == ["walk(n1, n3)"]


def test_the_reduction_keeps_the_optimal_value_on_fifty_random_tasks(
        room_model: LearnedModel, blocks_model: LearnedModel) -> None:
    """25 Room tasks over ``At`` and ``Visited`` atoms (the counter-example layout) and 25
    blocks tasks over ``On`` (3 and 4 blocks), sampled from the paper's families: the
    product explored with every fluent, with those nothing reads projected away, and also
    without the actions static facts rule out, give the same optimal cost, or all no
    plan; and so does exploring only up to the optimum (the engine's default)."""
    from ltl2pddl.engines.vi.engine import _explore, _explore_focused
    from ltl2pddl.engines.vi.lifted import ground_lifted
    from ltl2pddl.engines.vi.mdp import solve_mdp
    from skills.blocks import BlocksWorld

    world, init = counterexample()
    rooms = [Atom(p, (f"r{i}",)) for i in range(1, 10) for p in ("At", "Visited")]
    cases: list[tuple[LearnedModel, Any, State, Any]] = []
    for k, family in enumerate(("sequential", "or_sequential", "recursive") * 9):
        if len(cases) == 25:
            break
        task = sample_tasks(family, rooms, 1, seed=100 + k)[0]
        cases.append((room_model, world.universe, init, task.formula))
    for k in range(25):
        blocks = BlocksWorld(3 + k % 2)
        start = blocks.reset(seed=k)
        on = [Atom("On", (a, b)) for a in blocks.names for b in blocks.names if a != b]
        task = sample_tasks(("sequential", "or_sequential", "recursive")[k % 3], on, 1,
                            seed=200 + k)[0]
        cases.append((blocks_model, blocks.universe, start, task.formula))
    reduced = 0
    for model, universe, start, formula in cases:
        product = compile_product(model, universe, start, ltl_to_automaton(formula))
        full = ground_lifted(product.problem, None)
        possible = full.relevant().possible()
        assert len(possible.actions) <= len(full.actions)
        if model is room_model:  # the moves through locks between rooms that have none
            assert len(possible.actions) < len(full.actions)
        whole, merged = _explore(full, 10**6, None), _explore(full.relevant(), 10**6, None)
        assert merged.n_states <= whole.n_states
        assert _explore(possible, 10**6, None).n_states == merged.n_states
        reduced += merged.n_states < whole.n_states
        focused, complete = _explore_focused(possible, 10**6, None)
        values = (solve_mdp(whole).value[0], solve_mdp(merged).value[0],
                  solve_mdp(_explore(possible, 10**6, None)).value[0],
                  solve_mdp(focused).value[0])
        assert len(set(values)) == 1 or all(math.isinf(v) for v in values), (formula, values)
        assert complete == math.isinf(values[0])  # only a task without a plan explores all
        assert focused.n_states <= merged.n_states
    assert reduced >= 20  # Room: the Visited atoms no task names; blocks: every fluent is read


def test_leaving_out_the_atoms_nothing_reads_keeps_every_value_on_fifty_random_tasks(
        room_model: LearnedModel, blocks_model: LearnedModel) -> None:
    """The model-level value iteration (the paper's planner, as ``follow`` and the
    stochastic example call it) on 20 Room tasks, 15 over blocks and 15 over a slippery
    Room model (every move fails with probability 0.2): leaving out the atoms no rule and
    no guard reads gives the same value and probability of success from the start, and a
    policy that answers for the world's whole states."""
    import dataclasses

    from skills.blocks import BlocksWorld

    world, init = counterexample()
    slippery = dataclasses.replace(room_model, rules=tuple(
        dataclasses.replace(rule, outcomes=tuple(
            dataclasses.replace(o, probability=0.8 * o.probability) for o in rule.outcomes))
        for rule in room_model.rules))
    rooms = [Atom(p, (f"r{i}",)) for i in range(1, 10) for p in ("At", "Visited")]
    families = ("sequential", "or_sequential", "recursive")
    cases: list[tuple[LearnedModel, Any, State, Any]] = []
    for k in range(20):
        task = sample_tasks(families[k % 3], rooms, 1, seed=300 + k)[0]
        cases.append((room_model, world.universe, init, task.formula))
    for k in range(15):
        task = sample_tasks(families[k % 3], rooms, 1, seed=400 + k)[0]
        cases.append((slippery, world.universe, init, task.formula))
    for k in range(15):
        blocks = BlocksWorld(3 + k % 2)
        on = [Atom("On", (a, b)) for a in blocks.names for b in blocks.names if a != b]
        task = sample_tasks(families[k % 3], on, 1, seed=500 + k)[0]
        cases.append((blocks_model, blocks.universe, blocks.reset(seed=k), task.formula))
    fewer = 0
    for model, universe, start, formula in cases:
        automaton = ltl_to_automaton(formula)
        whole = value_iteration(model, universe, start, automaton, reduce=False)
        small = value_iteration(model, universe, start, automaton)
        assert small.status == whole.status, formula
        if math.isinf(whole.value):
            assert math.isinf(small.value), formula
        else:
            assert small.value == pytest.approx(whole.value, rel=1e-9), formula
        assert small.success_probability == pytest.approx(whole.success_probability,
                                                          abs=1e-9), formula
        assert small.expanded <= whole.expanded
        fewer += small.expanded < whole.expanded
        if small.plan:  # the policy answers for the states the world passes through
            q, state = whole.start  # type: ignore[misc]
            for action in small.plan:
                assert small.policy[(q, state)] == action
                state = model.predict(state, action, universe)
                q = automaton.step(q, frozenset(state))
    assert fewer >= 30  # the Room cases: Visited atoms that neither rule nor task reads
