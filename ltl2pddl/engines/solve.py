"""Classical planners through unified-planning, with every plan validated before use.

Engines are chosen by our names (``registry.ENGINES``), which map to UP engine names and
to the pip package that provides them, so a missing engine is reported with what to
install. Each call runs in a forked child of the caller under hard limits (our own value
iteration, which keeps its limits itself, in the caller); see ``solve`` and ``forked``.
"""

from __future__ import annotations

import atexit
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ltl2pddl.engines import forked
from ltl2pddl.engines.registry import EngineSpec, PlannerNotAvailable, require
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.engines.worker import out_of_memory
from ltl2pddl.errors import (
    ArgumentTypeError,
    EngineError,
    expect_float,
    expect_int,
    expect_type,
    kind_of,
)

if TYPE_CHECKING:
    from unified_planning.model import Problem
    from unified_planning.plans import Plan, SequentialPlan

__all__ = ["InvalidPlan", "PlanResult", "PlanStatus", "PlannerNotAvailable", "quiet_up",
           "solve", "validate_plan"]


class InvalidPlan(EngineError):
    """An engine returned a plan that the validator rejects."""


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planner call; ``plan`` is validated when ``status`` is SOLVED."""

    engine: str
    status: PlanStatus
    plan: SequentialPlan | None = None
    seconds: float = 0.0
    message: str = ""
    log: str = field(default="", repr=False)
    optimal: bool = False
    peak_mb: float | None = None
    engine_seconds: float | None = None
    """The engine's own ``solve`` (its search, for the PDDL planners their whole run),
    without compilation, validation or the process around it: ``seconds`` less this is
    what the call cost besides planning."""
    metrics: Mapping[str, str] = field(default_factory=dict, repr=False)
    """The engine's own figures, as UP's result carries them (``ltl2pddl-vi``: the states
    it explored and how many per second)."""

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED


def quiet_up() -> None:
    """UP prints engine credits on first use; keep our output readable."""
    from unified_planning.shortcuts import get_environment

    get_environment().credits_stream = None


def validate_plan(problem: Problem, plan: Plan) -> tuple[bool, str]:
    """UP's sequential plan validator on ``problem``."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.shortcuts import PlanValidator

    with warnings.catch_warnings():
        # UP warns that it "cannot establish" support for kinds its validator handles
        # fine (e.g. the PDDL3 route's compiled problems); the verdict is what counts.
        warnings.simplefilter("ignore", UserWarning)
        with PlanValidator(name="sequential_plan_validator") as validator:
            result = validator.validate(problem, plan)
    ok = result.status == ValidationResultStatus.VALID
    return ok, "" if ok else str(getattr(result, "reason", result.status))


def solve(
    problem: Problem,
    planner: str = "fast-downward",
    timeout: float = 60.0,
    memory_mb: int | None = None,
    params: Mapping[str, Any] | None = None,
) -> PlanResult:
    """Solve a UP problem in a process of its own and validate the plan.

    The engine runs in a forked child of this process (``forked.run``), in its own
    process group, under a hard ``timeout`` (counted from the call, compilation
    included, and enforced by killing the group within ``forked.GRACE_SECONDS`` after
    it) and an optional memory limit (the child's own pages and each engine process's
    address space; a Java engine's heap), so an engine that ignores UP's timeout or eats
    memory cannot take the caller down with it. The fork costs milliseconds, and the
    child reads the problem itself, not its PDDL text. Engines that keep their own
    limits (``EngineSpec.in_process``) run here unless a memory limit is asked for. A
    plan the validator rejects raises InvalidPlan: a wrong answer is worse than none.

    ``params`` are the UP engine's parameters (``OneshotPlanner(params=...)``); by default
    those the registry gives the engine for this problem (``EngineSpec.quantified_params``).

    The arguments are checked before a process starts: ``timeout`` a finite number > 0
    (NaN would time out at once, infinity never stop the call), ``memory_mb`` an int >= 1
    or None, ``params`` a mapping with str keys.
    """
    from unified_planning.model import Problem as UPProblem

    if not isinstance(problem, UPProblem):
        hint = ("; pass its .problem" if isinstance(getattr(problem, "problem", None), UPProblem)
                else "")
        raise ArgumentTypeError("solve: problem must be a unified_planning Problem (such as "
                                f"compile_product(...).problem), got {kind_of(problem)}{hint}")
    expect_type(planner, str, "solve: planner", "a str, an engine name")
    timeout = expect_float(timeout, "solve: timeout", above=0)
    if memory_mb is not None:
        memory_mb = expect_int(memory_mb, "solve: memory_mb", minimum=1)
    if params is not None and (not isinstance(params, Mapping)
                               or not all(isinstance(k, str) for k in params)):
        raise ArgumentTypeError("solve: params must be a mapping from str parameter names "
                                f"to values, or None; got {kind_of(params)}")
    quiet_up()
    spec = require(planner)
    request = request_for(spec, problem, timeout, params)
    started = time.perf_counter()
    here = spec.in_process and memory_mb is None
    plan: SequentialPlan | None = None
    if here:
        reply, plan = _run_here(problem, request, timeout)
    else:
        reply = forked.run(problem, request, timeout, memory_mb, java=spec.java)
    seconds = time.perf_counter() - started
    status = PlanStatus(reply["status"]) if reply.get("status") in _WORDS else PlanStatus.ERROR
    log = reply.get("log", "")
    peak_mb, engine_seconds = reply.get("peak_mb"), reply.get("engine_seconds")
    metrics = reply.get("metrics") or {}
    if status is PlanStatus.SOLVED:
        if not here:
            plan = _plan_from_names(problem, reply["plan"])
        assert plan is not None
        ok, reason = validate_plan(problem, plan)
        if not ok:
            raise InvalidPlan(f"{planner} returned a plan the validator rejects: {reason}")
        return PlanResult(planner, status, plan, seconds, log=log,
                          optimal=bool(reply.get("optimal")), peak_mb=peak_mb,
                          engine_seconds=engine_seconds, metrics=metrics)
    status, message = _failure(status, reply, timeout, memory_mb)
    return PlanResult(planner, status, None, seconds, message, log, peak_mb=peak_mb,
                      engine_seconds=engine_seconds, metrics=metrics)


_WORDS = frozenset(s.value for s in PlanStatus)


def request_for(spec: EngineSpec, problem: Problem, timeout: float,
                params: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What ``worker.solve_problem`` is asked to run: the UP engine, its time, the
    compilations it always gets and its parameters (``default_params`` unless given)."""
    return {
        "engine": spec.up_name,
        "timeout": timeout,
        "compilations": list(spec.forced_compilations),
        "params": dict(params) if params is not None else default_params(spec, problem),
    }


def default_params(spec: EngineSpec, problem: Problem) -> dict[str, Any]:
    """The engine parameters ``solve`` uses unless told otherwise."""
    return dict(spec.quantified_params) if has_quantified_conditions(problem) else {}


def has_quantified_conditions(problem: Problem) -> bool:
    """Conditions with ``exists`` or ``forall``: what Fast Downward turns into axioms."""
    kind = problem.kind
    return bool(kind.has_existential_conditions() or kind.has_universal_conditions())


def _plan_from_names(problem: Problem, steps: list[list[Any]]) -> SequentialPlan:
    """The child's plan, as action and object names of ``problem`` (it mapped the plans of
    compiled problems back before answering), in ``problem``'s own actions and objects."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    return SequentialPlan([
        ActionInstance(problem.action(name), [problem.object(a) for a in args])
        for name, args in steps])


stop_workers = forked.stop_all
"""Kill every planner call still running and remove its folder (see ``forked.stop_all``)."""

atexit.register(stop_workers)


def _failure(status: PlanStatus, reply: dict[str, Any], timeout: float,
             memory_mb: int | None) -> tuple[PlanStatus, str]:
    """What a user should read when there is no plan. An engine's own state limit (MEMOUT
    in UP, which has no other word for it) is told apart from running out of memory."""
    log = reply.get("log", "")
    last = log.strip().splitlines()[-1][:300] if log.strip() else ""
    if status is PlanStatus.MEMOUT and "state_limit" in last:
        return PlanStatus.TOO_LARGE, last
    if status in (PlanStatus.ERROR, PlanStatus.UNSOLVABLE) and out_of_memory(log):
        # An engine process that hit its limit (Fast Downward's Python driver or its
        # translator, say) fails with a traceback, which UP reports as an internal error,
        # or even as "unsolvable", from the exit code; so does a child that died of it.
        status, last = PlanStatus.MEMOUT, ""
    messages = {
        PlanStatus.UNSOLVABLE: "no plan exists",
        PlanStatus.TIMEOUT: f"no plan within {timeout:.3g} s",
        PlanStatus.MEMOUT: f"out of memory ({memory_mb} MB)" if memory_mb
        else "out of memory",
    }
    engine_status = reply.get("engine_status")
    message = messages.get(status, f"engine status {engine_status}" if engine_status else "")
    if status in (PlanStatus.ERROR, PlanStatus.MEMOUT) and last:
        message = f"{message}: {last}" if message else last
    return status, message or f"engine status {status}"


def _run_here(problem: Problem, request: dict[str, Any], timeout: float
              ) -> tuple[dict[str, Any], SequentialPlan | None]:
    """The child's own code, in this process (``EngineSpec.in_process``): the same
    compilations and reply, without the process. The plan comes back in ``problem``'s
    actions and objects."""
    from ltl2pddl.engines.worker import prepare, solve_problem

    try:
        with warnings.catch_warnings():
            prepare()
            return solve_problem(problem, dict(request, deadline=time.time() + timeout))
    except Exception as exc:  # noqa: BLE001 - reported as the child would report it
        return {"status": PlanStatus.ERROR.value, "plan": [],
                "log": f"{type(exc).__name__}: {exc}"}, None
