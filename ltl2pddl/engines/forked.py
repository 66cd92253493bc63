"""One planner call in a forked child of the caller, under hard limits.

A call used to start a fresh ``python -m ltl2pddl.engines.worker``, which imported
unified-planning and parsed the problem's PDDL text again: about 2 s of start-up on this
machine, against a quarter of a second for Fast Downward's own run on a small product.
A fork costs milliseconds, and the child already holds the problem as the caller built
it, so nothing is written or parsed between the two. The child keeps what the worker
gave: its own session and folder (killed and removed as a whole), a hard deadline
enforced from outside, a memory limit, and the processes the engine starts recorded and
killed with it. The plan comes back as action and object names of the caller's problem.

The child only runs unified-planning and the engines; it never returns into the
caller's code (``_child`` ends in ``os._exit``), so the caller's ``finally`` blocks,
``atexit`` handlers and buffered output are not run twice. Threads of the caller (torch's
pool, a progress bar's monitor) do not exist in the child, which does not use them.
"""

from __future__ import annotations

import contextlib
import gc
import json
import os
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.engines.worker import logged_peak_kb
from ltl2pddl.io.pipes import read_until

GRACE_SECONDS = 0.5
"""How long after its deadline a call may still answer before its process group is
killed. The engine is given only what is left of the timeout (``worker.engine_timeout``),
so an engine that honours UP's timeout answers by the deadline; this margin only covers
writing the reply, and keeps ``timeout`` the hard limit a user asked for (an engine that
ignores it is stopped within ``timeout`` plus this)."""

ENGINE_PROCESSES = "engine-processes"
"""File in the call's folder listing the pid of every process the engine starts."""

_LIVE_GROUPS: set[int] = set()
"""Process groups of the calls running now (each child leads its own session)."""
_LIVE_DIRS: set[str] = set()
"""Their working folders."""

_HELD_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


def stop_all() -> None:
    """Kill every call's process group still running and remove their folders.

    A child has its own session, so nothing kills it when its caller dies; each call
    cleans up after itself in ``finally``, and this is for a caller that is stopping
    everything at once (the command line on SIGINT or SIGTERM, or the interpreter's exit)
    and cannot be sure a signal did not land between a fork and its ``try``.
    """
    for group in list(_LIVE_GROUPS):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(group, signal.SIGKILL)
        _LIVE_GROUPS.discard(group)
    for folder in list(_LIVE_DIRS):
        shutil.rmtree(folder, ignore_errors=True)
        _LIVE_DIRS.discard(folder)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Defer SIGINT and SIGTERM while a process or folder is created and registered, so
    that the exception their handlers raise cannot leave one that nobody knows of; a
    signal that arrived meanwhile is delivered on leaving."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


JVM_OWN_MB = 56
"""What a Java VM holds besides its heap (code, classes, threads): ``java -version`` peaks
at 35 MB resident here, ENHSP at 52 MB besides a full 16 MB heap."""

JAVA_MIN_MB = JVM_OWN_MB + 16
"""The smallest memory limit a Java engine is started under: below it, the VM alone
would break the limit, so the call is a memory-out without starting it."""


def java_heap_option(memory_mb: int) -> str:
    """A Java engine's memory limit, as a heap limit: the JVM reserves far more address
    space than it uses, so an address-space limit that is fair to the others makes it
    fail at start-up. The heap gets what the VM itself leaves of the limit."""
    return f"-Xmx{max(16, memory_mb - JVM_OWN_MB)}m"


def run(problem: Any, request: dict[str, Any], timeout: float, memory_mb: int | None,
        java: bool = False) -> dict[str, Any]:
    """The reply of ``worker.solve_problem`` on ``problem`` run in a forked child, with
    the plan as ``[action name, [object names]]`` of ``problem``; a child killed at the
    deadline gives a TIMEOUT reply, one that died an ERROR (or MEMOUT) reply."""
    request = dict(request, deadline=time.time() + timeout)
    kill_at = time.monotonic() + timeout + GRACE_SECONDS
    with signals_held():
        workdir = tempfile.mkdtemp(prefix="ltl2pddl-engine-")
        _LIVE_DIRS.add(workdir)
    try:
        with signals_held():
            read_end, write_end = os.pipe()
            pid = os.fork()
            if pid == 0:  # the child: never leaves _child
                os.close(read_end)
                _child(problem, request, write_end, workdir, memory_mb, java)
            _LIVE_GROUPS.add(pid)
        os.close(write_end)
        watch = _Watch(pid, workdir, memory_mb)
        try:
            answer = read_until(read_end, kill_at, watch)
        finally:
            os.close(read_end)
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(pid, signal.SIGKILL)  # what the engine left behind
            _kill_engine_groups(workdir)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(pid, 0)
            _LIVE_GROUPS.discard(pid)
        if answer is None and watch.held_kb is not None:
            return {"status": PlanStatus.MEMOUT.value, "plan": [],
                    "log": f"the planner process held {watch.held_kb / 1024:.0f} MB of its "
                           f"own, over the limit of {memory_mb} MB, and was stopped"}
        if answer is None:
            return {"status": PlanStatus.TIMEOUT.value, "plan": [],
                    "log": "killed at the process-level timeout"}
        try:
            reply: dict[str, Any] = json.loads(answer.decode("utf-8", "replace"))
        except json.JSONDecodeError:
            return {"status": PlanStatus.ERROR.value, "plan": [],
                    "log": f"engine process died: {_last_line(workdir)}"}
        return _with_peak(reply, watch)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
        _LIVE_DIRS.discard(workdir)


class _Watch:
    """What the call's processes hold, asked ten times a second while the child runs.

    The child's own pages (written since the fork, copies of the caller's included, as
    ``smaps_rollup`` counts them) against the memory limit: the address-space limit
    (``_limit_own_growth``) alone is not enough, since a child of a large caller
    inherits the caller's free heap and fills it without growing its address space
    (pyperplan held 52 MB of its own under a 20 MB limit in the test process).

    The engine processes' peak resident size (``VmHWM``, which a look before they end
    keeps): the kernel's rusage figure for a child counts the pages of the process it
    was forked from, here the whole caller (300 MB and more for any engine).

    Each look costs about 2 ms."""

    def __init__(self, pid: int, workdir: str, memory_mb: int | None) -> None:
        self.rollup = f"/proc/{pid}/smaps_rollup"
        self.listing = Path(workdir, ENGINE_PROCESSES)
        self.limit_kb = None if memory_mb is None else memory_mb * 1024
        self.held_kb: int | None = None
        """What the child held when it was found over the limit."""
        self.engine_peak_kb = 0
        self.own_peak_kb = 0
        """The most the child was seen to hold of its own."""

    def __call__(self) -> bool:
        self._look_at_engines()
        held = _fields_kb(self.rollup, ("Private_Clean", "Private_Dirty", "Swap"))
        if held is None:
            return True
        self.own_peak_kb = max(self.own_peak_kb, held)
        if self.limit_kb is not None and held > self.limit_kb:
            self.held_kb = held
            return False
        return True

    def _look_at_engines(self) -> None:
        try:
            pids = self.listing.read_text(encoding="utf-8").split()
        except OSError:
            return
        for pid in pids:
            peak = _fields_kb(f"/proc/{pid}/status", ("VmHWM",))
            if peak is not None:
                self.engine_peak_kb = max(self.engine_peak_kb, peak)


def _fields_kb(path: str, fields: tuple[str, ...]) -> int | None:
    """The sum of ``fields`` (in kB) of a ``/proc`` file; None if it cannot be read (the
    process is gone) or holds none of them."""
    total, seen = 0, False
    try:
        with open(path, encoding="ascii", errors="replace") as lines:
            for line in lines:
                name, _, rest = line.partition(":")
                if name in fields:
                    total += int(rest.split()[0])
                    seen = True
    except (OSError, ValueError, IndexError):
        return None
    return total if seen else None


def _with_peak(reply: dict[str, Any], watch: _Watch) -> dict[str, Any]:
    """The reply, its peak memory the largest of what the child grew by (its own figure),
    what the watch saw it and the engine processes hold, and what the engine logged of
    its components (Fast Downward's translator and search, which the watch sees only if
    they run long)."""
    logged = logged_peak_kb(reply.get("log", "")) or 0
    own_mb = float(reply.get("peak_mb") or 0.0)
    watched = max(watch.own_peak_kb, watch.engine_peak_kb, logged)
    return dict(reply, peak_mb=round(max(own_mb, watched / 1024.0), 1))


def _last_line(workdir: str) -> str:
    try:
        lines = Path(workdir, "engine.log").read_text(encoding="utf-8",
                                                     errors="replace").strip().splitlines()
    except OSError:
        lines = []
    return lines[-1][:300] if lines else "no output"


def _kill_engine_groups(workdir: str) -> None:
    """Kill the process groups of the planners the child started: UP gives each a session
    of its own, out of reach of the child's group (see ``_record_engine_processes``)."""
    try:
        pids = Path(workdir, ENGINE_PROCESSES).read_text(encoding="utf-8").split()
    except OSError:
        return
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError, ValueError):
            os.killpg(int(pid), signal.SIGKILL)


_DIED = json.dumps({"status": PlanStatus.ERROR.value, "plan": [],
                    "log": "the planner process could not write its reply"}).encode()


def _child(problem: Any, request: dict[str, Any], out: int, workdir: str,
           memory_mb: int | None, java: bool) -> None:
    """The forked child: set itself up as a worker of its own, solve, write the reply to
    ``out`` and exit. It must never return or raise into the caller's stack."""
    code = 0
    try:
        reply = _solve_here(problem, request, workdir, memory_mb, java)
        data = json.dumps(reply).encode()
    except MemoryError:
        data = json.dumps({"status": PlanStatus.MEMOUT.value, "plan": [],
                           "log": "MemoryError in the planner process"}).encode()
    except BaseException:  # noqa: BLE001 - anything else is the reply we could not make
        data, code = _DIED, 1
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(out, view):]
    finally:
        os._exit(code)


def _solve_here(problem: Any, request: dict[str, Any], workdir: str,
                memory_mb: int | None, java: bool) -> dict[str, Any]:
    from ltl2pddl.engines.worker import prepare, solve_problem

    os.setsid()
    # The caller's objects are not this process's to collect: a full collection would
    # touch, and so copy, every page of the caller's heap that holds one.
    gc.freeze()
    for signum in _HELD_SIGNALS:  # the caller's handlers raise into the caller's code
        signal.signal(signum, signal.SIG_DFL)
    # Held while the caller forked; a blocked mask is inherited, and the engines this
    # process starts should get the signals as usual.
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD_SIGNALS)
    os.chdir(workdir)
    # The engine's own temporary files (UP's PDDL planners write the problem into a
    # TemporaryDirectory, which a killed child cannot remove) go under the folder too, so
    # removing it leaves nothing behind; fixed names some engines write into the current
    # folder (Fast Downward's output.sas) cannot collide with another call's.
    for name in ("TMPDIR", "TEMP", "TMP"):
        os.environ[name] = workdir
    tempfile.tempdir = None
    _redirect_output(workdir)
    engine_limit = None
    if memory_mb is not None:
        if java and memory_mb < JAVA_MIN_MB:
            return {"status": PlanStatus.MEMOUT.value, "plan": [],
                    "log": f"a Java VM needs about {JVM_OWN_MB} MB besides its heap; this "
                           f"engine was not started under {memory_mb} MB (give it at "
                           f"least {JAVA_MIN_MB})"}
        if java:
            os.environ["JAVA_TOOL_OPTIONS"] = java_heap_option(memory_mb)
        else:
            engine_limit = memory_mb
            _limit_own_growth(memory_mb)
    started = _record_engine_processes(Path(workdir) / ENGINE_PROCESSES, engine_limit)
    baseline = _reset_peak()
    try:
        prepare()
        reply, plan = solve_problem(problem, request)
    except MemoryError:
        raise
    except FileNotFoundError as exc:
        return {"status": PlanStatus.ERROR.value, "plan": [],
                "log": f"the engine could not start: {exc.filename or exc} is missing"}
    except Exception as exc:  # noqa: BLE001 - reported to the caller, which raises
        return {"status": PlanStatus.ERROR.value, "plan": [],
                "log": f"{type(exc).__name__}: {exc}"}
    ends = _signal_ends(started)
    if ends and plan is None:  # its last line is what the user reads of a failure
        reply = dict(reply, log="\n".join([reply.get("log", ""), *ends]).strip())
    steps: list[list[Any]] = []
    if plan is not None:
        for instance in plan.actions:
            steps.append([instance.action.name,
                          [p.object().name for p in instance.actual_parameters]])
    return dict(reply, plan=steps, peak_mb=_peak_mb(baseline))


def _redirect_output(workdir: str) -> None:
    """The child's standard streams go to a log in its folder, not into the caller's
    terminal or pipes (whose last line names a crash)."""
    log = os.open(Path(workdir, "engine.log"), os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(log, 1)
    os.dup2(log, 2)
    os.close(null)
    os.close(log)
    # Python's own streams may not write to descriptors 1 and 2 (a test runner's
    # capture, a notebook's); rebind them too.
    sys.stdout = sys.stderr = open(1, "w", encoding="utf-8", errors="replace",  # noqa: SIM115
                                   buffering=1, closefd=False)


def _status_kb(field: str) -> int | None:
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(f"{field}:"):
                return int(line.split()[1])
    return None


def _limit_own_growth(memory_mb: int) -> None:
    """Let this process's address space grow by at most ``memory_mb`` beyond what the
    fork gave it (the caller's own, torch's reservations included), so that an engine
    running in Python (pyperplan, value iteration, UP's compilers) gets the same budget
    in any caller; the engine processes it starts get ``memory_mb`` itself."""
    import resource

    size_kb = _status_kb("VmSize") or 0
    cap = size_kb * 1024 + memory_mb * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))


def _reset_peak() -> int:
    """Reset this process's peak resident size to its present one (Linux' clear_refs),
    and return that size in kB: the child starts with the caller's pages, which are not
    the engine's memory."""
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
    return _status_kb("VmRSS") or 0


def _peak_mb(baseline_kb: int) -> float:
    """What this process's resident size grew by at its peak; the engine processes' own
    peaks are added by the caller (``_with_peak``)."""
    own = max(0, (_status_kb("VmHWM") or 0) - baseline_kb)
    return round(own / 1024.0, 1)


def _signal_ends(started: list[Any]) -> list[str]:
    """How the engine processes that a signal ended were ended: UP's result says only
    "internal error" of a planner killed by the kernel's out-of-memory killer or by a
    user."""
    ends = []
    for process in started:
        code = process.returncode
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            ends.append(f"the engine process {_program(process.args)} was killed by {name}")
    return ends


def _program(args: Any) -> str:
    """The program a process ran, by name: the script, for a Python interpreter's."""
    words = [str(a) for a in args] if isinstance(args, (list, tuple)) else [str(args)]
    if len(words) > 1 and Path(words[0]).name.startswith("python"):
        return Path(words[1]).name
    return Path(words[0]).name


def _record_engine_processes(listing: Path, memory_mb: int | None) -> list[Any]:
    """Note every process this child starts in ``listing``, and give each the memory
    limit; the processes themselves are returned, to read how they ended.

    UP starts planners in sessions of their own (``start_new_session=True``), so killing
    this child's process group does not reach them; the caller reads the list and kills
    each of those groups too (``_kill_engine_groups``). The child has one thread, so a
    ``preexec_fn`` is safe here."""
    import resource
    import subprocess

    original = subprocess.Popen.__init__

    def limit() -> None:
        assert memory_mb is not None
        cap = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    def init(self: subprocess.Popen[Any], *args: Any, **kwargs: Any) -> None:
        if memory_mb is not None and kwargs.get("preexec_fn") is None:
            kwargs["preexec_fn"] = limit
        original(self, *args, **kwargs)
        started.append(self)
        with listing.open("a", encoding="utf-8") as out:
            out.write(f"{self.pid}\n")

    started: list[Any] = []
    subprocess.Popen.__init__ = init  # type: ignore[method-assign]
    return started
