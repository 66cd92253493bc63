"""Plans for an instruction on a user's PDDL problem: solved on the product, checked on the
original.

A plan handed to a user is a plan of THEIR problem. So after an engine's plan of the product
has passed UP's validator there (inside ``solve``), it is mapped back to the original
problem's actions and checked again, independently of the product: UP's ``PlanValidator``
on the original problem (its goal too, unless the instruction dropped it), and the trace of
the plan, simulated by UP's ``SequentialSimulator`` on the original problem, read by the
instruction's automaton, which must end accepting. PDDL3 constraints, which UP's validator
refuses, are checked on that trace by our own LTLf evaluator (``ltl2pddl.ltl.trace``).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Any

from unified_planning.model import Problem
from unified_planning.plans import SequentialPlan

from ltl2pddl.compile.automaton import guard_atoms
from ltl2pddl.compile.instruction import InstructionProduct
from ltl2pddl.core.symbols import Atom
from ltl2pddl.engines.solve import InvalidPlan, PlanResult, solve, validate_plan
from ltl2pddl.engines.status import PlanStatus

__all__ = ["PlanCheck", "PlannedInstruction", "check_original_plan", "checked_problem",
           "plan_cost", "plan_instruction", "trace_labels"]


@dataclass(frozen=True)
class PlanCheck:
    """A plan of the original problem judged without the product."""

    valid: bool
    reason: str
    labels: tuple[frozenset[Atom], ...] = field(default=(), repr=False)
    """The label of each state of the plan's trace (the atoms the instruction reads)."""
    automaton_states: tuple[int, ...] = ()
    constraints_checked: bool = False
    """True when the problem's PDDL3 constraints were checked on the trace (and held)."""


def checked_problem(instruction: InstructionProduct) -> Problem:
    """The original problem as the validator must see it: without its trajectory
    constraints (UP's validator refuses them; the trace check takes them over), and without
    its goal when the instruction dropped it."""
    problem = instruction.original.clone()
    problem.clear_trajectory_constraints()
    if not instruction.compiled.kept_goal:
        problem.clear_goals()
    return problem


def check_original_plan(instruction: InstructionProduct, plan: SequentialPlan) -> PlanCheck:
    """Is ``plan`` (in the original problem's actions) valid there, and does its trace
    satisfy the instruction and the problem's constraints?"""
    problem = checked_problem(instruction)
    plan = _in_problem(problem, plan)
    ok, reason = validate_plan(problem, plan)
    if not ok:
        return PlanCheck(False, f"not a valid plan of the original problem: {reason}")
    labels = trace_labels(problem, plan, _read_atoms(instruction), instruction.atoms.resolve)
    automaton = instruction.automaton
    q = automaton.step(automaton.initial, labels[0])
    states = [q]
    for label in labels[1:]:
        q = automaton.step(q, label)
        states.append(q)
    if q not in automaton.accepting:
        return PlanCheck(False, f"its trace does not satisfy the instruction: the automaton "
                                f"ends in a state that does not accept ({q})", labels,
                         tuple(states))
    if instruction.constraints is not None:
        from ltl2pddl.ltl.trace import holds_on_trace

        if not holds_on_trace(instruction.constraints, labels):
            return PlanCheck(False, "its trace breaks the problem's PDDL3 constraints",
                             labels, tuple(states))
    return PlanCheck(True, "", labels, tuple(states), instruction.constraints is not None)


def _read_atoms(instruction: InstructionProduct) -> tuple[Atom, ...]:
    """The atoms whose values the checks read: the automaton's and the formula's."""
    return tuple(dict.fromkeys([*guard_atoms(instruction.automaton),
                                *sorted(instruction.formula.atoms())]))


def _in_problem(problem: Problem, plan: SequentialPlan) -> SequentialPlan:
    """The plan's steps as action instances of ``problem`` (a clone has its own actions)."""
    from unified_planning.plans import ActionInstance

    return SequentialPlan([
        ActionInstance(problem.action(step.action.name),
                       [problem.object(p.object().name) for p in step.actual_parameters])
        for step in plan.actions])


def trace_labels(problem: Problem, plan: SequentialPlan, atoms: tuple[Atom, ...],
                 resolve: Any) -> tuple[frozenset[Atom], ...]:
    """The label of every state of the plan's trace, s0 first, by UP's simulator."""
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator

    expressions = [(atom, resolve(atom, "the instruction")) for atom in atoms]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        simulator = UPSequentialSimulator(problem)
    state = simulator.get_initial_state()

    def label(up_state: Any) -> frozenset[Atom]:
        return frozenset(atom for atom, expr in expressions
                         if up_state.get_value(expr).bool_constant_value())

    labels = [label(state)]
    for step in plan.actions:
        state = simulator.apply(state, step.action, step.actual_parameters)
        assert state is not None  # the validator accepted the plan
        labels.append(label(state))
    return tuple(labels)


def plan_cost(problem: Problem, plan: SequentialPlan) -> float:
    """The plan's cost under the problem's action-cost metric (its length without one), as
    UP's validator evaluates it. Only the actions are judged here, not the goal nor the
    constraints (a plan for an instruction without the goal need not reach it); a plan
    that is not executable has no cost and raises."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.shortcuts import PlanValidator

    from ltl2pddl.errors import EngineError

    problem = problem.clone()
    problem.clear_trajectory_constraints()
    problem.clear_goals()
    plan = _in_problem(problem, plan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with PlanValidator(name="sequential_plan_validator") as validator:
            result = validator.validate(problem, plan)
    if result.status != ValidationResultStatus.VALID:
        raise EngineError(f"the plan is not executable in {problem.name!r}, so it has no "
                          f"cost: {getattr(result, 'reason', result.status)}")
    if not result.metric_evaluations:
        return float(len(plan.actions))
    value = next(iter(result.metric_evaluations.values()))
    return float(value.constant_value()) if hasattr(value, "constant_value") else float(value)


@dataclass(frozen=True)
class PlannedInstruction:
    """One engine's answer on a compiled instruction, after the checks on the original.

    ``status`` is the engine's, or INVALID when a check rejected its plan; ``plan`` is the
    plan of the original problem once it mapped back (also when a check rejected it)."""

    planner: str
    status: PlanStatus
    seconds: float
    message: str
    plan: SequentialPlan | None = None
    check: PlanCheck | None = None
    result: PlanResult | None = None

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED


def plan_instruction(instruction: InstructionProduct, planner: str = "fast-downward",
                     timeout: float = 60.0, memory_mb: int | None = None) -> PlannedInstruction:
    """Solve the product with ``planner`` (its own process and limits, see ``solve``), map
    the plan back to the original problem and check it there."""
    started = time.perf_counter()
    try:
        result = solve(instruction.problem, planner, timeout=timeout, memory_mb=memory_mb)
    except InvalidPlan as exc:
        return PlannedInstruction(planner, PlanStatus.INVALID, time.perf_counter() - started,
                                  str(exc))
    if not result.solved or result.plan is None:
        return PlannedInstruction(planner, result.status, result.seconds, result.message,
                                  result=result)
    plan = instruction.map_back_plan(result.plan)
    check = check_original_plan(instruction, plan)
    if not check.valid:
        return PlannedInstruction(planner, PlanStatus.INVALID, result.seconds,
                                  f"{planner} returned a plan that fails on the original "
                                  f"problem: {check.reason}", plan, check, result)
    return PlannedInstruction(planner, PlanStatus.SOLVED, result.seconds, result.message,
                              plan, check, result)
