"""Following an instruction in a world: the automaton reads the world, surprises cause replans."""

from __future__ import annotations

import functools
from collections.abc import Callable

import pytest

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction, State
from ltl2pddl.core.world import ExecutionResult
from ltl2pddl.data.collect import collect_parallel
from ltl2pddl.execution.follow import follow, follow_tasks, tasks_table
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from ltl2pddl.ltl.samplers import Task
from skills.blocks import BlocksWorld

TASK = "F(On(red,blue) & F On(green,red))"


class FlakyBlocks(BlocksWorld):
    """Symbolic blocks whose skill for ``flaky`` fails its first ``failures`` attempts,
    restoring the world, as a PyBullet skill that drops a cube does."""

    def __init__(self, flaky: GroundAction, failures: int) -> None:
        super().__init__(4)
        self.flaky, self.failures = flaky, failures
        self.attempts: list[GroundAction] = []

    def execute(self, action: GroundAction) -> ExecutionResult:
        self.attempts.append(action)
        if action == self.flaky and self.failures > 0:
            self.failures -= 1
            return ExecutionResult(self.labels(), False, 1.0)
        return super().execute(action)


def satisfied(world: BlocksWorld, formula: str, trace: list[State]) -> bool:
    return ltl_to_automaton(parse_formula(formula, world.universe)).accepts(trace)


@pytest.mark.engines
def test_plan_executes_and_automaton_reads_the_world(blocks_model: LearnedModel) -> None:
    world = BlocksWorld(4)
    automaton = ltl_to_automaton(parse_formula(TASK, world.universe))
    run = follow(world, blocks_model, automaton, "fast-downward", seed=0)
    assert run.accepted, run.failure
    assert run.replans == 0 and not any(s.surprise for s in run.steps)
    trace = [world.reset(0)] + [s.observed for s in run.steps]
    assert satisfied(world, TASK, trace)
    assert run.steps[-1].automaton_state in automaton.accepting
    assert all(s.automaton_state not in automaton.accepting for s in run.steps[:-1])


@pytest.mark.engines
def test_failed_skill_triggers_a_replan_from_the_reached_state(
    blocks_model: LearnedModel,
) -> None:
    # seed 0: blue on red on green, yellow alone; every plan starts by picking blue
    world = FlakyBlocks(GroundAction("Pick", ("blue",)), failures=2)
    automaton = ltl_to_automaton(parse_formula(TASK, world.universe))
    run = follow(world, blocks_model, automaton, "fast-downward", seed=0)
    assert run.accepted, run.failure
    assert run.replans == 2
    surprises = [s for s in run.steps if s.surprise]
    assert len(surprises) == 2 and all(not s.success for s in surprises)
    assert all(s.observed == world.reset(0) for s in surprises)
    # the operator after each failure is the retried one, from the new plan's start
    assert world.attempts[:3] == [GroundAction("Pick", ("blue",))] * 3


@pytest.mark.engines
def test_gives_up_after_max_replans(blocks_model: LearnedModel) -> None:
    world = FlakyBlocks(GroundAction("Pick", ("blue",)), failures=100)
    automaton = ltl_to_automaton(parse_formula(TASK, world.universe))
    run = follow(world, blocks_model, automaton, "fast-downward", seed=0, max_replans=2)
    assert not run.accepted
    assert run.replans == 2 and "gave up after 2 replans" in run.failure


@pytest.mark.engines
def test_unexpected_outcome_that_violates_the_instruction_stops_the_run(
    blocks_model: LearnedModel,
) -> None:
    """G-style constraint: never hold blue. A world whose Pick(red) grabs blue instead
    makes the automaton die, and the run says so rather than replanning forever."""

    class Clumsy(BlocksWorld):
        def execute(self, action: GroundAction) -> ExecutionResult:
            if action == GroundAction("Pick", ("yellow",)):
                action = GroundAction("Pick", ("blue",))
            return super().execute(action)

    world = Clumsy(4)
    formula = "!Holding(blue) U On(yellow,blue)"
    automaton = ltl_to_automaton(parse_formula(formula, world.universe))
    run = follow(world, blocks_model, automaton, "fast-downward", seed=0)
    assert not run.accepted
    assert "can no longer be satisfied" in run.failure
    assert Atom("Holding", ("blue",)) in run.steps[-1].observed


@pytest.mark.engines
def test_tasks_already_true_at_the_start_get_another_start(blocks_model: LearnedModel) -> None:
    world = BlocksWorld(4)
    # seed 0 starts with blue on red: this task holds before any move from there
    formula = parse_formula("F On(blue,red)", world.universe)
    records = follow_tasks(world, blocks_model, [Task("sequential", formula, str(formula))],
                           seed=0)
    assert records[0].accepted and records[0].operators > 0 and records[0].seed != 0
    assert "| sequential | 1 | 1 (100%) |" in tasks_table(records)


def test_parallel_collection_is_the_same_whatever_the_worker_count() -> None:
    make = functools.partial(BlocksWorld, 4)
    one = collect_parallel(make, 6, 20, seed=3, workers=1)
    two = collect_parallel(make, 6, 20, seed=3, workers=2)
    assert one.trajectories == two.trajectories
    assert one.metadata == two.metadata
    other = collect_parallel(make, 6, 20, seed=4, workers=1)
    assert other.trajectories != one.trajectories


def test_parallel_collection_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError, match="workers"):
        collect_parallel(functools.partial(BlocksWorld, 4), 2, 5, workers=0)


@pytest.mark.engines
@pytest.mark.parametrize("engine", ["fast-downward-opt", "symk-opt", "ltl2pddl-vi"])
def test_action_costs_steer_the_plan(blocks_model: LearnedModel, engine: str) -> None:
    """Seed 0: blue on red on green, yellow alone. Unit costs let optimal planners park
    blue on yellow or on the table; pricing Place(blue,yellow) high must rule it out
    while the plan stays as short (6 operators) and still satisfies the task."""
    world = BlocksWorld(4)
    automaton = ltl_to_automaton(parse_formula(TASK, world.universe))
    dear = GroundAction("Place", ("blue", "yellow"))
    cheap = GroundAction("PutOnTable", ("blue",))

    def costs() -> Callable[[GroundAction], float]:
        return lambda action: 50.0 if action == dear else 10.0

    run = follow(world, blocks_model, automaton, engine, seed=0, costs=costs)
    actions = [s.action for s in run.steps]
    assert run.accepted and len(actions) == 6
    assert dear not in actions and cheap in actions
    with pytest.raises(ValueError, match="finite and >= 0"):
        follow(world, blocks_model, automaton, engine, seed=0,
               costs=lambda: (lambda action: -1.0))
