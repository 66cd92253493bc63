"""What one planner call runs: a unified-planning engine on a UP problem, compiled first
where the engine needs it.

``ltl2pddl.engines.solve.solve`` runs this in a forked child of the caller
(``forked.run``), whose process group is killed when its time is up, because some
engines ignore UP's ``timeout`` (pyperplan, tamer) and others spawn children; and, for
engines that keep their own limits (value iteration), in the caller itself.

Engines that cannot read a feature get UP's compilers first. The quantifier
remover runs alone (chained with others in one call it fails on existential
conditions in UP 1.3), and optimal Fast Downward always gets it (the request's
``compilations``, from ``registry.EngineSpec.forced_compilations``): FD turns negated
existential preconditions into axioms, which its admissible heuristics refuse.
"""

from __future__ import annotations

import re
import time
import warnings
from collections.abc import Sequence
from typing import Any

from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.errors import EngineError

FALLBACK_COMPILATIONS = {
    "QUANTIFIERS_REMOVING": ("EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS", "FORALL_EFFECTS"),
    "DISJUNCTIVE_CONDITIONS_REMOVING": ("DISJUNCTIVE_CONDITIONS",),
    "NEGATIVE_CONDITIONS_REMOVING": ("NEGATIVE_CONDITIONS",),
    "CONDITIONAL_EFFECTS_REMOVING": ("CONDITIONAL_EFFECTS",),
}
"""UP's compilers an engine may need, in the order they run, each with the features it
removes: it runs only when the problem has one of them and the engine reads none (UP 1.3's
negative-conditions remover drops action costs, so it must not run for an engine that reads
negative conditions anyway, as optimal Fast Downward does on a problem with conditional
effects, which it does not read)."""


def _compile(problem: Any, engine: Any, forced: Sequence[str] = (), name: str = "the engine"
             ) -> tuple[Any, list[Any]]:
    """``problem`` through the compilers ``engine`` (its UP class) needs, and their results
    (to map the plan back)."""
    from unified_planning.engines import CompilationKind
    from unified_planning.shortcuts import Compiler

    if (problem.kind.has_actions_cost()
            and not engine.supported_kind().has_actions_cost()):
        raise EngineError(f"{name} does not plan with action costs, which this problem's "
                          f"metric asks for; use an engine that does (fast-downward, "
                          f"fast-downward-opt, symk-opt, enhsp, ltl2pddl-vi)")
    results = []
    for kind_name in [*forced, *(k for k in FALLBACK_COMPILATIONS if k not in forced)]:
        if kind_name not in forced and not _needed(problem, engine, kind_name):
            continue
        kind = getattr(CompilationKind, kind_name)
        try:
            with Compiler(problem_kind=problem.kind, compilation_kind=kind) as compiler:
                result = compiler.compile(problem, kind)
        except Exception:  # noqa: BLE001 - a compiler that does not apply is skipped
            continue
        _check_costs_kept(result.problem, kind_name)
        problem = result.problem
        results.append(result)
    return problem, results


def _needed(problem: Any, engine: Any, compilation: str) -> bool:
    """Does ``engine`` need ``compilation`` on ``problem``: it reads the problem only without
    a feature that the compilation removes?"""
    if engine.supports(problem.kind) or _only_integral_costs_missing(problem, engine):
        return False
    features = set(problem.kind.features)
    readable = set(engine.supported_kind().features)
    return any(f in features and f not in readable for f in FALLBACK_COMPILATIONS[compilation])


def _unread_metrics(problem: Any, engine: Any) -> list[Any]:
    """The quality metrics a satisficing engine that reads no action costs (pyperplan) is
    spared: it would refuse the problem for them, and it optimises nothing anyway. The
    witness encoding prices its bookkeeping at 0 with such a metric (``compile.witness``).
    An optimal engine keeps them, and is refused: its optimum would be another one."""
    from unified_planning.engines import OptimalityGuarantee

    metrics = list(problem.quality_metrics)
    if not metrics or engine.supported_kind().has_actions_cost():
        return []
    if engine.satisfies(OptimalityGuarantee.SOLVED_OPTIMALLY):
        return []
    return metrics if all(_bookkeeping(m) for m in metrics) else []


def _bookkeeping(metric: Any) -> bool:
    """A cost metric of unit costs but for 0-cost actions: the plan length without the
    encoding's bookkeeping steps. A user's own costs are never dropped (the engine is
    refused instead)."""
    if not metric.is_minimize_action_costs():
        return False
    values = [metric.default, *metric.costs.values()]
    return all(v is not None and v.is_constant() and v.constant_value() in (0, 1)
               for v in values) and metric.default is not None \
        and metric.default.constant_value() == 1


def _check_costs_kept(problem: Any, compilation: str) -> None:
    """UP 1.3's negative-conditions remover rebuilds the cost metric without a default, so
    an action it did not map loses its cost, and the PDDL writer then fails on ``None``;
    planning on such a problem would optimise something else. Say so instead."""
    for metric in problem.quality_metrics:
        if metric.is_minimize_action_costs():
            lost = [a.name for a in problem.actions if metric.get_action_cost(a) is None]
            if lost:
                raise EngineError(
                    f"UP's {compilation} compiler dropped the action costs of "
                    f"{', '.join(lost[:3])}{' and others' if len(lost) > 3 else ''}; this "
                    f"engine cannot plan with these costs")


def _only_integral_costs_missing(problem: Any, engine: Any) -> bool:
    """PDDL functions read back as reals, so integer action costs (ours: the skills'
    critic costs, see ``compile_product``) look unsupported to engines that take integer
    costs only; no compiler changes that. They are fine when every value is integral."""
    missing = set(problem.kind.features) - set(engine.supported_kind().features)
    if missing != {"REAL_NUMBERS_IN_ACTIONS_COST"}:
        return False
    if "INT_NUMBERS_IN_ACTIONS_COST" not in engine.supported_kind().features:
        return False
    for fluent, value in problem.initial_values.items():
        if fluent.type.is_real_type() or fluent.type.is_int_type():
            number = value.constant_value()
            if int(number) != number:
                return False
    return True


def prepare() -> None:
    """Our own engine registered with UP, and UP's credits and warnings silenced."""
    from unified_planning.shortcuts import get_environment

    from ltl2pddl.engines.vi.engine import register

    register()
    get_environment().credits_stream = None
    warnings.simplefilter("ignore")


def solve_problem(problem: Any, request: dict[str, Any]) -> tuple[dict[str, Any], Any]:
    """Run the request's engine on a UP ``problem`` (compiled first where it must be):
    the reply without its plan, and the plan (None unless solved) in ``problem``'s own
    actions and objects. Both routes of ``solve`` hand it the caller's problem itself,
    not its PDDL text: on a learned product, writing and re-reading the PDDL cost
    several times the search."""
    from unified_planning.shortcuts import get_environment

    engine_name = request["engine"]
    engine_class = get_environment().factory.engine(engine_name)  # what it reads, asked once
    writer = None
    if _undefined_initial_values(problem, engine_class):
        problem, writer = _through_pddl(problem)
    unread = _unread_metrics(problem, engine_class)
    if unread:  # put back when done: the problem may be the caller's own
        problem.clear_quality_metrics()
    try:
        return _solve_compiled(problem, request, engine_name, engine_class, writer)
    finally:
        if unread:
            problem.clear_quality_metrics()
            for metric in unread:
                problem.add_quality_metric(metric)


def _solve_compiled(problem: Any, request: dict[str, Any], engine_name: str,
                    engine_class: Any, writer: Any) -> tuple[dict[str, Any], Any]:
    from unified_planning.engines import PlanGenerationResultStatus as Status
    from unified_planning.shortcuts import OneshotPlanner

    compiled, compilations = _compile(problem, engine_class, request.get("compilations", ()),
                                      engine_name)
    timeout = engine_timeout(request)
    if timeout is not None and timeout <= 0:
        return {"status": PlanStatus.TIMEOUT.value, "engine_status": "TIMEOUT",
                "log": "the time was up before the engine could start"}, None
    with OneshotPlanner(name=engine_name, params=request.get("params") or None) as engine:
        started = time.perf_counter()
        result = engine.solve(compiled, timeout=timeout)
        engine_seconds = time.perf_counter() - started
    log = "\n".join(str(m.message) for m in (result.log_messages or []))[-20000:]
    status = verdict(engine_name, PlanStatus.from_up(result.status), log)
    plan = None
    if status is PlanStatus.SOLVED:
        plan = result.plan
        for compilation in reversed(compilations):
            plan = plan.replace_action_instances(compilation.map_back_action_instance)
        if writer is not None:
            plan = _plan_of(writer, plan)
    return {
        "status": status.value,
        "engine_status": result.status.name,
        "optimal": result.status == Status.SOLVED_OPTIMALLY,
        "engine_seconds": round(engine_seconds, 4),
        "metrics": {str(k): str(v) for k, v in (result.metrics or {}).items()},
        "log": log,
        "compilations": [type(c).__name__ for c in compilations],
    }, plan


DRIVER_ENGINES = ("fast-downward", "symk")
"""Engines run by Fast Downward's driver (SymK is a fork), which logs each component's
exit code (``search exit code: 11``)."""

_EXIT_CODE = re.compile(r"\b(?:translate|preprocess|search) exit code: (-?\d+)")
_PROVED_UNSOLVABLE_CODES = frozenset({10, 11, 12})  # translate, search; search space exhausted
_OUT_OF_MEMORY_CODES = frozenset({20, 22, 24})
_OUT_OF_TIME_CODES = frozenset({21, 23})

ENHSP_PROOF = "Problem unsolvable"
"""What ENHSP prints when its search space is exhausted. UP's wrapper reads any run that
exits 0 without a plan file as "unsolvable, proven", a JVM that caught its own
OutOfMemoryError included."""

OUT_OF_MEMORY_WORDS = ("MemoryError", "std::bad_alloc", "java.lang.OutOfMemoryError",
                       "failed to map segment from shared object", "Cannot allocate memory")
"""What an engine's log holds when it ran out of memory."""


def out_of_memory(log: str) -> bool:
    """Does an engine's log (or a dead planner process's last words) say it ran out of
    memory?"""
    return any(word in log for word in OUT_OF_MEMORY_WORDS)


def verdict(engine: str, status: PlanStatus, log: str) -> PlanStatus:
    """The status an engine's own output supports, not UP's reading of its exit.

    "Unsolvable" needs the engine's proof: Fast Downward's and SymK's exit codes
    (``driver_verdict``), ENHSP's own sentence; pyperplan and our value iteration run in
    this process and say so only when their search space is exhausted. An unsolvable
    claim next to an out-of-memory message is a memory-out."""
    if status is PlanStatus.SOLVED:
        return status
    if engine.startswith(DRIVER_ENGINES):
        status = driver_verdict(status, log)
    elif engine == "enhsp" and status is PlanStatus.UNSOLVABLE and ENHSP_PROOF not in log:
        status = PlanStatus.ERROR
    if status in (PlanStatus.UNSOLVABLE, PlanStatus.ERROR) and out_of_memory(log):
        return PlanStatus.MEMOUT
    return status


def driver_verdict(status: PlanStatus, log: str) -> PlanStatus:
    """The status a Fast Downward driver's exit codes support, not UP's reading of them.

    UP reads exit codes 1–3 without a plan (out of memory or time after a plan was due,
    and also a Python traceback in the driver, exit 1) as "no plan found", which we would
    report as unsolvable: a driver that failed to load a shared library under a memory
    limit was reported as "no plan exists" for a solvable task. Unsolvable needs the
    component's own verdict (10, 11, 12); memory and time have theirs; anything else,
    including a driver that never logged an exit code, is an error."""
    if status is PlanStatus.SOLVED:
        return status
    codes = [int(code) for code in _EXIT_CODE.findall(log)]
    if not codes:
        return PlanStatus.ERROR if status is PlanStatus.UNSOLVABLE else status
    last = codes[-1]
    if last in _PROVED_UNSOLVABLE_CODES:
        return PlanStatus.UNSOLVABLE
    if last in _OUT_OF_MEMORY_CODES:
        return PlanStatus.MEMOUT
    if last in _OUT_OF_TIME_CODES:
        return PlanStatus.TIMEOUT
    return status if status in (PlanStatus.MEMOUT, PlanStatus.TIMEOUT) else PlanStatus.ERROR


_UNDEFINED = frozenset({"UNDEFINED_INITIAL_SYMBOLIC", "UNDEFINED_INITIAL_NUMERIC"})


def _undefined_initial_values(problem: Any, engine: Any) -> bool:
    """Fluents without an initial value, which ``engine`` (its UP class) refuses: UP's own
    compilers make such problems (its PDDL3 route). In PDDL text they read as false (the
    closed world), which is what the engine should see."""
    undefined = _UNDEFINED & set(problem.kind.features)
    return bool(undefined) and not undefined <= set(engine.supported_kind().features)


def _through_pddl(problem: Any) -> tuple[Any, Any]:
    """``problem`` written as PDDL and read back (unset fluents false), with the writer
    that maps its names back."""
    from unified_planning.io import PDDLReader, PDDLWriter

    writer = PDDLWriter(problem)
    return PDDLReader().parse_problem_string(writer.get_domain(), writer.get_problem()), writer


def _plan_of(writer: Any, plan: Any) -> Any:
    """A plan of the problem read back from PDDL, in the written problem's own actions and
    objects (the writer's items)."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    return SequentialPlan([
        ActionInstance(writer.get_item_named(a.action.name),
                       [writer.get_item_named(p.object().name) for p in a.actual_parameters])
        for a in plan.actions])


def engine_timeout(request: dict[str, Any]) -> float | None:
    """The seconds the engine may take: what is left until the request's ``deadline``
    (wall-clock time, set by the caller when it started the call), so that compilation
    counts against the user's ``--timeout`` instead of adding to it. The caller kills
    the call's process group shortly after the deadline in any case."""
    timeout = request.get("timeout")
    deadline = request.get("deadline")
    if deadline is None:
        return timeout
    left = float(deadline) - time.time()
    return left if timeout is None else min(float(timeout), left)


_LOGGED_PEAK = re.compile(r"^(?:Translator peak memory|Peak memory): (\d+) KB", re.MULTILINE)


def logged_peak_kb(log: str) -> int | None:
    """The largest peak memory a Fast Downward (or SymK) component logged, in kB: they
    run one after the other, and each logs its own."""
    figures = [int(kb) for kb in _LOGGED_PEAK.findall(log)]
    return max(figures) if figures else None
