"""Solve a compiled product, read the plan back, check it twice: the one pipeline.

Everything that plans for an instruction (``follow``, ``ltl2pddl solve``, the engine
checks and benchmarks, the examples) goes through ``plan_task``, so every plan anyone
executes or counts has passed both checks: UP's PlanValidator on the product (inside
``solve``) and a replay of the domain operators through the learned model with the
automaton reading the labels. A plan that fails either is reported as INVALID, never
handed on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ltl2pddl.compile.product import ProductProblem
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.engines.solve import InvalidPlan, PlanResult, solve
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.errors import EngineError
from ltl2pddl.execution.replay import Replay, replay
from ltl2pddl.io.plans import plan_to_ground_actions


@dataclass(frozen=True)
class PlannedTask:
    """One planner's answer on a product, after both checks.

    ``status`` is the engine's, or INVALID when UP's PlanValidator or the replay rejected
    its plan. ``plan`` holds the domain operators whenever the engine's plan passed UP's
    validator (also when the replay then rejected it, so that its length can be reported);
    ``replay`` is the replay of that plan.
    """

    planner: str
    status: PlanStatus
    seconds: float
    message: str
    plan: tuple[GroundAction, ...] | None = None
    replay: Replay | None = None
    result: PlanResult | None = None
    """The engine's answer as ``solve`` returned it; None when its plan failed UP's validator."""

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def valid(self) -> bool | None:
        """True for a plan that passed both checks, False for a rejected one, None when the
        engine gave no plan."""
        if self.solved:
            return True
        return False if self.status is PlanStatus.INVALID else None

    @property
    def peak_mb(self) -> float | None:
        return None if self.result is None else self.result.peak_mb

    @property
    def engine_seconds(self) -> float | None:
        """The engine's own run within ``seconds`` (see ``PlanResult.engine_seconds``)."""
        return None if self.result is None else self.result.engine_seconds

    @property
    def actions(self) -> tuple[GroundAction, ...]:
        """The checked plan, or an EngineError that says why the planner gave none (callers
        that branch on ``solved`` first never see it)."""
        if not self.solved or self.plan is None:
            raise EngineError(f"{self.planner} has no checked plan: {self.failure}")
        return self.plan

    @property
    def failure(self) -> str:
        """One line for a user: why there is no plan to execute ("" when there is one)."""
        if self.solved:
            return ""
        if self.status is PlanStatus.INVALID:
            return self.message
        return f"{self.planner}: {self.status} ({self.message})"


def plan_task(
    model: LearnedModel,
    product: ProductProblem,
    planner: str = "fast-downward",
    timeout: float = 60.0,
    memory_mb: int | None = None,
) -> PlannedTask:
    """Solve ``product`` with ``planner`` (in its own process, see ``solve``), map the plan
    back to the domain's operators and replay it through ``model`` from the product's start.
    """
    started = time.perf_counter()
    try:
        result = solve(product.problem, planner, timeout=timeout, memory_mb=memory_mb)
    except InvalidPlan as exc:  # the engine's plan failed UP's PlanValidator
        return PlannedTask(planner, PlanStatus.INVALID, time.perf_counter() - started,
                           str(exc))
    if not result.solved or result.plan is None:
        return PlannedTask(planner, result.status, result.seconds, result.message,
                           result=result)
    plan = tuple(plan_to_ground_actions(product.exported, result.plan))
    check = replay(model, product.exported.universe, product.initial_state, product.automaton,
                   plan, start=product.initial_automaton_state)
    if not check.accepted:
        return PlannedTask(planner, PlanStatus.INVALID, result.seconds,
                           f"{planner} returned a plan that does not replay through the model "
                           f"and automaton: {check.failure}", plan, check, result)
    return PlannedTask(planner, PlanStatus.SOLVED, result.seconds, result.message, plan, check,
                       result)
