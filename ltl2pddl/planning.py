"""Classical planners through unified-planning, with every plan validated before use.

Engines are chosen by our names, which map to UP engine names and to the pip
package that provides them, so a missing engine is reported with what to install.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

ENGINES: dict[str, tuple[str, str]] = {
    # our name: (UP engine name, pip package)
    "fast-downward": ("fast-downward", "up-fast-downward"),
    "fast-downward-opt": ("fast-downward-opt", "up-fast-downward"),
    "symk-opt": ("symk-opt", "up-symk"),
    "enhsp": ("enhsp", "up-enhsp"),
    "pyperplan": ("pyperplan", "up-pyperplan"),
}


class PlannerNotAvailable(RuntimeError):
    """The engine is unknown, or its package is not installed."""


class InvalidPlan(RuntimeError):
    """An engine returned a plan that the validator rejects."""


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planner call; ``plan`` is validated when ``status == 'solved'``."""

    engine: str
    status: str  # solved | unsolvable | timeout | error
    plan: Any = None
    seconds: float = 0.0
    message: str = ""
    log: str = field(default="", repr=False)

    @property
    def solved(self) -> bool:
        return self.status == "solved"


def quiet_up() -> None:
    """UP prints engine credits on first use; keep our output readable."""
    from unified_planning.shortcuts import get_environment

    get_environment().credits_stream = None


def up_engine_name(planner: str) -> str:
    if planner not in ENGINES:
        raise PlannerNotAvailable(
            f"unknown planner {planner!r}; choose one of {', '.join(ENGINES)}"
        )
    up_name, package = ENGINES[planner]
    from unified_planning.shortcuts import get_environment

    if up_name not in get_environment().factory.engines:
        raise PlannerNotAvailable(
            f"planner {planner!r} is not installed; install it with `pip install {package}`"
        )
    return up_name


def validate_plan(problem: Any, plan: Any) -> tuple[bool, str]:
    """UP's sequential plan validator on ``problem``."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.shortcuts import PlanValidator

    with PlanValidator(name="sequential_plan_validator") as validator:
        result = validator.validate(problem, plan)
    ok = result.status == ValidationResultStatus.VALID
    return ok, "" if ok else str(getattr(result, "reason", result.status))


def solve(problem: Any, planner: str = "fast-downward", timeout: float = 60.0) -> PlanResult:
    """Solve a UP problem and validate the plan; raise InvalidPlan if the engine lied."""
    from unified_planning.engines import PlanGenerationResultStatus as Status
    from unified_planning.shortcuts import OneshotPlanner

    quiet_up()
    up_name = up_engine_name(planner)
    started = time.perf_counter()
    with OneshotPlanner(name=up_name) as engine:
        result = engine.solve(problem, timeout=timeout)
    seconds = time.perf_counter() - started
    log = "\n".join(str(m.message) for m in (result.log_messages or []))
    if result.status in (Status.SOLVED_SATISFICING, Status.SOLVED_OPTIMALLY):
        ok, reason = validate_plan(problem, result.plan)
        if not ok:
            raise InvalidPlan(f"{planner} returned a plan the validator rejects: {reason}")
        return PlanResult(planner, "solved", result.plan, seconds, log=log)
    if result.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
        return PlanResult(planner, "unsolvable", None, seconds, "no plan exists", log)
    if result.status == Status.TIMEOUT:
        return PlanResult(planner, "timeout", None, seconds, f"no plan within {timeout:g} s", log)
    return PlanResult(planner, "error", None, seconds, f"engine status {result.status.name}", log)
