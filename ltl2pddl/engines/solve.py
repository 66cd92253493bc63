"""Classical planners through unified-planning, with every plan validated before use.

Engines are chosen by our names (``registry.ENGINES``), which map to UP engine names and
to the pip package that provides them, so a missing engine is reported with what to
install. Each call runs in its own process under hard limits (our own value iteration,
which keeps its limits itself, in the caller's); see ``solve``.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.engines.registry import EngineSpec, PlannerNotAvailable, require
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.errors import (
    ArgumentTypeError,
    EngineError,
    expect_float,
    expect_int,
    expect_type,
    kind_of,
)

if TYPE_CHECKING:
    from unified_planning.io import PDDLWriter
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
    """Solve a UP problem in a separate process and validate the plan.

    The engine runs in its own process group under a hard ``timeout`` (counted from the
    worker's start, start-up included, and enforced by killing the group within
    ``WORKER_GRACE_SECONDS`` after it) and an optional address-space limit, so an engine
    that ignores UP's timeout or eats memory cannot take the caller down with it. A plan
    the validator rejects raises InvalidPlan: a wrong answer is worse than none.

    ``params`` are the UP engine's parameters (``OneshotPlanner(params=...)``); by default
    those the registry gives the engine for this problem (``EngineSpec.quantified_params``).

    The arguments are checked before a process starts: ``timeout`` a finite number > 0
    (NaN would time out at once, infinity never stop the worker), ``memory_mb`` an int >= 1
    or None, ``params`` a mapping with str keys.
    """
    from unified_planning.io import PDDLWriter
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
    request = {
        "engine": spec.up_name,
        "timeout": timeout,
        "compilations": list(spec.forced_compilations),
        "params": dict(params) if params is not None else default_params(spec, problem),
    }
    started = time.perf_counter()
    writer: PDDLWriter | None = None
    here: SequentialPlan | None = None
    if spec.in_process and memory_mb is None:
        reply, here = _run_here(problem, request, timeout)
    else:
        writer = PDDLWriter(problem)
        request.update(domain=writer.get_domain(), problem=writer.get_problem())
        reply = _run_worker(request, timeout, memory_mb, java=spec.java)
    seconds = time.perf_counter() - started
    status = PlanStatus(reply["status"]) if reply.get("status") in _WORDS else PlanStatus.ERROR
    log = reply.get("log", "")
    if status is PlanStatus.SOLVED:
        plan = here if writer is None else _plan_from_reply(writer, reply["plan"])
        ok, reason = validate_plan(problem, plan)
        if not ok:
            raise InvalidPlan(f"{planner} returned a plan the validator rejects: {reason}")
        return PlanResult(planner, status, plan, seconds, log=log,
                          optimal=bool(reply.get("optimal")), peak_mb=reply.get("peak_mb"))
    status, message = _failure(status, reply, timeout, memory_mb)
    return PlanResult(planner, status, None, seconds, message, log, peak_mb=reply.get("peak_mb"))


_WORDS = frozenset(s.value for s in PlanStatus)


def default_params(spec: EngineSpec, problem: Problem) -> dict[str, Any]:
    """The engine parameters ``solve`` uses unless told otherwise."""
    return dict(spec.quantified_params) if has_quantified_conditions(problem) else {}


def has_quantified_conditions(problem: Problem) -> bool:
    """Conditions with ``exists`` or ``forall``: what Fast Downward turns into axioms."""
    kind = problem.kind
    return bool(kind.has_existential_conditions() or kind.has_universal_conditions())


def _plan_from_reply(writer: PDDLWriter, steps: list[list[Any]]) -> SequentialPlan:
    """The worker's plan, in the PDDL names of the text it was given, as UP objects of the
    caller's problem."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    instances = []
    for name, args in steps:
        action = writer.get_item_named(name)
        objects = [writer.get_item_named(a) for a in args]
        instances.append(ActionInstance(action, objects))
    return SequentialPlan(instances)


def _failure(status: PlanStatus, reply: dict[str, Any], timeout: float,
             memory_mb: int | None) -> tuple[PlanStatus, str]:
    """What a user should read when there is no plan. An engine's own state limit (MEMOUT
    in UP, which has no other word for it) is told apart from running out of memory."""
    log = reply.get("log", "")
    last = log.strip().splitlines()[-1][:300] if log.strip() else ""
    if status is PlanStatus.MEMOUT and "state_limit" in last:
        return PlanStatus.TOO_LARGE, last
    messages = {
        PlanStatus.UNSOLVABLE: "no plan exists",
        PlanStatus.TIMEOUT: f"no plan within {timeout:g} s",
        PlanStatus.MEMOUT: f"out of memory ({memory_mb} MB)" if memory_mb
        else "out of memory",
    }
    message = messages.get(status, f"engine status {reply.get('engine_status', status)}")
    if status in (PlanStatus.ERROR, PlanStatus.MEMOUT) and last:
        message += f": {last}"
    return status, message


WORKER_GRACE_SECONDS = 0.5
"""How long after its deadline a worker may still answer before its process group is
killed. The worker gives the engine only what is left of ``timeout`` once it has started
up (see ``worker.run``), so an engine that honours UP's timeout answers by the deadline;
this margin only covers writing the reply, and keeps ``timeout`` the hard limit a user
asked for (an engine that ignores it is stopped within ``timeout`` plus this)."""

_LIVE_GROUPS: set[int] = set()
"""Process groups of the workers running now (a worker leads its own session)."""
_LIVE_DIRS: set[str] = set()
"""Their working folders."""


def stop_workers() -> None:
    """Kill every worker process group still running and remove their folders.

    A worker has its own session, so nothing kills it when its caller dies; each call
    cleans up after itself in ``finally``, and this is for a caller that is stopping
    everything at once (the command line on SIGINT or SIGTERM, or the interpreter's exit)
    and cannot be sure a signal did not land between a start and its ``try``.
    """
    for group in list(_LIVE_GROUPS):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(group, signal.SIGKILL)
        _LIVE_GROUPS.discard(group)
    for folder in list(_LIVE_DIRS):
        shutil.rmtree(folder, ignore_errors=True)
        _LIVE_DIRS.discard(folder)


atexit.register(stop_workers)

_HELD_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Defer SIGINT and SIGTERM while a process or folder is created and registered, so
    that the exception their handlers raise cannot leave one that nobody knows of; a
    signal that arrived meanwhile is delivered on leaving."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _run_worker(
    request: dict[str, Any], timeout: float, memory_mb: int | None, java: bool = False
) -> Any:
    """Run the worker under the limits. A Java engine gets its memory limit as a JVM
    heap limit instead: the JVM reserves far more address space than it uses, so an
    address-space limit that is fair to the others makes it fail at start-up."""
    extra_env = {}
    if java and memory_mb is not None:
        extra_env["JAVA_TOOL_OPTIONS"] = f"-Xmx{max(256, memory_mb - 512)}m"

    # Each engine gets its own working directory: some UP engines (Fast Downward's
    # plan files, for one) write fixed file names into the current directory, so two
    # runs side by side would read each other's plans.
    with _signals_held():
        workdir = tempfile.mkdtemp(prefix="ltl2pddl-engine-")
        _LIVE_DIRS.add(workdir)
    try:
        cap = memory_mb if memory_mb is not None and not java else None
        return _run_in(workdir, request, timeout, cap, extra_env)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
        _LIVE_DIRS.discard(workdir)


def _run_here(problem: Problem, request: dict[str, Any], timeout: float
              ) -> tuple[dict[str, Any], SequentialPlan | None]:
    """The worker's own code, in this process (``EngineSpec.in_process``), on the problem
    itself: the same compilations and reply, without the process or the PDDL round trip.
    The plan comes back in ``problem``'s actions and objects."""
    from ltl2pddl.engines.worker import prepare, solve_problem

    try:
        with warnings.catch_warnings():
            prepare()
            return solve_problem(problem, dict(request, deadline=time.time() + timeout))
    except Exception as exc:  # noqa: BLE001 - reported as the worker would report it
        return {"status": PlanStatus.ERROR.value, "plan": [],
                "log": f"{type(exc).__name__}: {exc}"}, None


def _kill_engine_groups(workdir: str) -> None:
    """Kill the process groups of the planners the worker started: UP gives each a session
    of its own, out of reach of the worker's group (see ``worker._record_engine_processes``)."""
    from ltl2pddl.engines.worker import ENGINE_PROCESSES

    try:
        pids = Path(workdir, ENGINE_PROCESSES).read_text(encoding="utf-8").split()
    except OSError:
        return
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError, ValueError):
            os.killpg(int(pid), signal.SIGKILL)


def _address_space_limit(memory_mb: int | None) -> Callable[[], None] | None:
    """The worker's address-space limit, set in the child before it runs Python (None: no
    limit, and no ``preexec_fn``, which is unsafe in a process with threads). The signals
    held while it starts are inherited as blocked; the worker unblocks them itself."""
    if memory_mb is None:
        return None

    def limit() -> None:
        import resource

        cap = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    return limit


def _run_in(
    workdir: str,
    request: dict[str, Any],
    timeout: float,
    memory_mb: int | None,
    extra_env: dict[str, str],
) -> Any:
    env = dict(os.environ, **extra_env)
    # The engine's own temporary files (UP's PDDL planners write the problem into a
    # TemporaryDirectory, which a killed worker cannot remove) go under our folder too,
    # so removing it leaves nothing behind.
    env.update(TMPDIR=workdir, TEMP=workdir, TMP=workdir)
    package_root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    # The deadline is wall-clock time, which the worker shares; the kill is on this
    # process's monotonic clock.
    request = dict(request, deadline=time.time() + timeout)
    kill_at = time.monotonic() + timeout + WORKER_GRACE_SECONDS
    with _signals_held():
        proc = subprocess.Popen(
            [sys.executable, "-m", "ltl2pddl.engines.worker"],
            cwd=workdir,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            preexec_fn=_address_space_limit(memory_mb),
        )
        _LIVE_GROUPS.add(proc.pid)
    try:
        out, err = proc.communicate(json.dumps(request),
                                    timeout=max(0.0, kill_at - time.monotonic()))
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return {"status": PlanStatus.TIMEOUT.value, "plan": [],
                "log": "killed at the process-level timeout"}
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # children the engine left behind
        _kill_engine_groups(workdir)
        _LIVE_GROUPS.discard(proc.pid)
        if proc.returncode is None:  # interrupted: reap it, SIGKILL is not refused
            proc.wait()
    try:
        return json.loads(out)
    except json.JSONDecodeError:
        tail = (err or out or "").strip().splitlines()[-1:] or ["no output"]
        status = PlanStatus.MEMOUT if "MemoryError" in (err or "") else PlanStatus.ERROR
        return {"status": status.value, "plan": [], "log": f"engine process died: {tail[0]}"}
