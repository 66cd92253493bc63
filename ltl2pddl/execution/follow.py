"""Following an instruction in a world: plan, execute, watch the automaton, replan.

The plan comes from the learned model, but the automaton reads the labels the world
produces, not the model's predictions: that is what the user asked about. When an
operator does something other than what the model said (a skill failed and the world
rolled back, or physics did something unexpected), the run replans from the state and
automaton state it actually reached, up to ``max_replans`` times. A failed operator is
not a step of the trace (the world restored itself; in the product only operators that
apply are steps), so the automaton does not read it. A run ends when the automaton
accepts, when it reaches a state from which acceptance is impossible (the instruction
is violated for good), or when planning fails.

Learning while acting. With an ``adapt`` (``learners.repair.Relearner``, which holds the
model's training data), every executed operator is kept as data, and when the world
contradicts the model (an operator the model allowed failed, or did something the model
gives no probability) and the world does not report the surprise as a disturbance
(``ExecutionResult.disturbed``: a skill that slipped, someone else moving things), that
operator's rules are relearned from all the data before replanning, so the same wrong
rule does not fail again. The run's result holds the adapted model and every revision.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence, Set
from dataclasses import dataclass, replace
from typing import Protocol

from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.revision import Revision
from ltl2pddl.core.symbols import GroundAction, State, Transition, Universe
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.execution.plan import PlannedTask, plan_task
from ltl2pddl.ltl.liveness import AutomatonLike, live_states
from ltl2pddl.ltl.samplers import Task


@dataclass(frozen=True)
class Step:
    """One executed operator: what the model expected, what the world did."""

    action: GroundAction
    expected: State
    observed: State
    success: bool
    automaton_state: int
    seconds: float
    before: State | None = None
    """The state the operator was attempted in."""
    disturbed: bool = False
    """The world reported the outcome as not the operator's doing
    (``ExecutionResult.disturbed``)."""
    foreseen: bool = True
    """Whether the model gave the observed outcome a non-zero probability: a surprise it
    foresaw (a rule with a known failure rate) teaches it nothing."""

    @property
    def surprise(self) -> bool:
        return self.observed != self.expected

    @property
    def contradicts_model(self) -> bool:
        """A surprise to learn from: unforeseen, and not reported as a disturbance."""
        return not self.foreseen and not self.disturbed


class Adapter(Protocol):
    """What ``follow`` needs to learn while acting (``learners.repair.Relearner``)."""

    def observe(self, transition: Transition, universe: Universe) -> None:
        """Keep one executed transition as data."""
        ...

    def relearn(self, model: LearnedModel, operator: str,
                evidence: Sequence[Transition] = ()) -> Revision:
        """``model`` with ``operator``'s rules relearned from all the data."""
        ...


@dataclass(frozen=True)
class FollowResult:
    accepted: bool
    steps: tuple[Step, ...]
    plans: tuple[tuple[GroundAction, ...], ...]
    """Every plan made, the first and one per replan."""
    initial_automaton_state: int
    planning_seconds: float
    seconds: float
    failure: str = ""
    planner_status: PlanStatus | None = None
    """How the last planner call ended when the run stopped for want of a checked plan (an
    engine failure is not the world's answer, and commands exit differently on it)."""
    model: LearnedModel | None = None
    """The model the run ended with: the given one, or its adaptation."""
    revisions: tuple[Revision, ...] = ()
    """Every relearning, in order (only with ``adapt``)."""

    @property
    def replans(self) -> int:
        return max(0, len(self.plans) - 1)

    @property
    def operators(self) -> int:
        return len(self.steps)


@dataclass
class Observer:
    """Callbacks for progress output; all optional."""

    planned: Callable[[tuple[GroundAction, ...], float, int], None] | None = None
    starting: Callable[[GroundAction, int], None] | None = None
    """Called before each operator with the automaton state so far."""
    executed: Callable[[Step], None] | None = None
    relearned: Callable[[Revision], None] | None = None
    """Called after an operator's rules were relearned from a surprise."""


def follow(
    world: SymbolicWorld,
    model: LearnedModel,
    automaton: AutomatonLike,
    planner: str = "fast-downward",
    seed: int | None = None,
    timeout: float = 60.0,
    max_replans: int = 10,
    observer: Observer | None = None,
    costs: Callable[[], Callable[[GroundAction], float]] | None = None,
    adapt: Adapter | None = None,
) -> FollowResult:
    """Run the instruction from ``world.reset(seed)`` until it is satisfied or hopeless.

    ``costs``, when given, is asked for a cost function before every (re)plan, since
    what an operator costs depends on where things are now (see
    ``skills.blocks.costs``); the planner then minimises the total cost. ``adapt``
    learns while acting (module doc); ``FollowResult.model`` is then the adapted model.
    """
    started = time.perf_counter()
    run = _Run(world, model, automaton, world.universe, live_states(automaton),
               observer or Observer())
    state = world.reset(seed=seed)
    q0 = automaton.step(automaton.initial, frozenset(state))
    q = q0
    steps: list[Step] = []
    plans: list[tuple[GroundAction, ...]] = []
    revisions: list[Revision] = []
    planning = 0.0

    def result(accepted: bool, failure: str = "",
               status: PlanStatus | None = None) -> FollowResult:
        return FollowResult(accepted, tuple(steps), tuple(plans), q0, planning,
                            time.perf_counter() - started, failure, status, run.model,
                            tuple(revisions))

    while True:
        verdict = _verdict(run, q, len(plans), max_replans)
        if verdict is not None:
            return result(*verdict)
        answer = _plan_from(run, state, q, planner, timeout, costs)
        planning += answer.seconds
        if not answer.solved:  # never executed: a plan is handed on only once checked
            return result(False, answer.failure, answer.status)
        plan = answer.actions
        plans.append(plan)
        if run.watch.planned is not None:
            run.watch.planned(plan, answer.seconds, len(plans) - 1)
        executed, q, state = _execute_plan(run, plan, q, state, adapt)
        steps.extend(executed)
        if adapt is not None and executed and executed[-1].contradicts_model:
            revision = _relearn(run, adapt, executed[-1])  # before the verdict: what was
            revisions.append(revision)  # learned serves the next task even if this one ends
            run = replace(run, model=revision.model)


def _relearn(run: _Run, adapt: Adapter, step: Step) -> Revision:
    """The surprising operator's rules relearned, the run's observer told."""
    assert step.before is not None
    evidence = Transition(step.before, step.action, step.observed)
    revision = adapt.relearn(run.model, step.action.operator, (evidence,))
    if run.watch.relearned is not None:
        run.watch.relearned(revision)
    return revision


@dataclass(frozen=True)
class _Run:
    """What stays fixed while one instruction is followed, for the steps of ``follow``."""

    world: SymbolicWorld
    model: LearnedModel
    automaton: AutomatonLike
    universe: Universe
    live: Set[int]
    watch: Observer


def _verdict(run: _Run, q: int, plans_made: int, max_replans: int) -> tuple[bool, str] | None:
    """``(accepted, failure)`` when the run ends in automaton state ``q`` before planning
    again, None when it should (re)plan."""
    if q in run.automaton.accepting:
        return True, ""
    if q not in run.live:
        return False, (f"the automaton reached q{q}, from which the instruction "
                       "can no longer be satisfied")
    if plans_made > max_replans:
        return False, f"gave up after {max_replans} replans"
    return None


def _plan_from(
    run: _Run,
    state: State,
    q: int,
    planner: str,
    timeout: float,
    costs: Callable[[], Callable[[GroundAction], float]] | None,
) -> PlannedTask:
    """Plan from the world state and automaton state actually reached, with costs asked for
    afresh since they depend on where things are now."""
    product = compile_product(run.model, run.universe, state, run.automaton, start=q,
                              costs=costs() if costs is not None else None)
    return plan_task(run.model, product, planner, timeout=timeout)


def _execute_plan(
    run: _Run, plan: Sequence[GroundAction], q: int, state: State, adapt: Adapter | None
) -> tuple[list[Step], int, State]:
    """Execute ``plan`` until the automaton accepts, becomes hopeless or the world surprises
    the model (the rest of the plan was made for a state not reached); the steps taken and
    the automaton and world state they reached."""
    steps: list[Step] = []
    for action in plan:
        step = _execute_step(run, action, q, state)
        if adapt is not None:
            adapt.observe(Transition(state, action, step.observed), run.universe)
        steps.append(step)
        q, state = step.automaton_state, step.observed
        if q in run.automaton.accepting or q not in run.live or step.surprise:
            break
    return steps, q, state


def _execute_step(run: _Run, action: GroundAction, q: int, state: State) -> Step:
    """Execute one operator; a failed one restored the world and is no step of the trace,
    so the automaton reads only a successful one's outcome."""
    distribution = run.model.distribution(state, action, run.universe)
    expected = distribution[0][0]
    if run.watch.starting is not None:
        run.watch.starting(action, q)
    t = time.perf_counter()
    outcome = run.world.execute(action)
    if outcome.success:
        q = run.automaton.step(q, frozenset(outcome.state))
    foreseen = any(s == outcome.state and p > 0 for s, p in distribution)
    step = Step(action, expected, outcome.state, outcome.success, q, time.perf_counter() - t,
                state, outcome.disturbed, foreseen)
    if run.watch.executed is not None:
        run.watch.executed(step)
    return step


@dataclass(frozen=True)
class TaskRecord:
    family: str
    formula: str
    seed: int
    accepted: bool
    operators: int
    replans: int
    skill_failures: int
    seconds: float
    planning_seconds: float
    failure: str
    relearns: int = 0
    relearn_seconds: float = 0.0


def follow_tasks(
    world: SymbolicWorld,
    model: LearnedModel,
    tasks: Iterable[Task],
    planner: str = "fast-downward",
    seed: int = 0,
    timeout: float = 60.0,
    max_replans: int = 10,
    progress: Callable[[TaskRecord], None] | None = None,
    costs: Callable[[], Callable[[GroundAction], float]] | None = None,
    adapt: Adapter | None = None,
) -> list[TaskRecord]:
    """Follow each task from its own start and record the outcome; with ``adapt``, each
    task starts from the model the one before ended with.

    Task ``i`` starts from ``reset(seed + i)``, or from the next of ``seed + i + k * 7919``
    where the instruction is not already satisfied: a task that holds before the robot
    moves would count as a success without testing anything.
    """
    from ltl2pddl.ltl import ltl_to_automaton

    records = []
    for i, task in enumerate(tasks):
        automaton = ltl_to_automaton(task.formula)
        start = seed + i
        for k in range(1, 50):
            if automaton.step(automaton.initial, world.reset(seed=start)) \
                    not in automaton.accepting:
                break
            start = seed + i + k * 7919
        run = follow(world, model, automaton, planner, seed=start, timeout=timeout,
                     max_replans=max_replans, costs=costs, adapt=adapt)
        if run.model is not None:
            model = run.model
        record = TaskRecord(task.family, task.text, start, run.accepted, run.operators,
                            run.replans, sum(not s.success for s in run.steps), run.seconds,
                            run.planning_seconds, run.failure, len(run.revisions),
                            sum(r.seconds for r in run.revisions))
        records.append(record)
        if progress is not None:
            progress(record)
    return records


def tasks_table(records: Sequence[TaskRecord]) -> str:
    """Markdown: per family, success rate and the means a user would ask about."""
    lines = ["| family | tasks | satisfied | mean operators | mean replans | "
             "mean skill failures | mean wall s | of which planning s |",
             "|---|---|---|---|---|---|---|---|"]
    for family in dict.fromkeys(r.family for r in records):
        rows = [r for r in records if r.family == family]
        n = len(rows)
        ok = sum(r.accepted for r in rows)

        def mean(values: Iterable[float], count: int = n) -> float:
            return sum(values) / count

        lines.append(
            f"| {family} | {n} | {ok} ({100 * ok / n:.0f}%) | "
            f"{mean(r.operators for r in rows):.1f} | {mean(r.replans for r in rows):.2f} | "
            f"{mean(r.skill_failures for r in rows):.2f} | {mean(r.seconds for r in rows):.1f} | "
            f"{mean(r.planning_seconds for r in rows):.1f} |")
    return "\n".join(lines)
