"""``--backend local``: worker processes on this machine, one job at a time each.

The pool is our own rather than ``multiprocessing.Pool``: a Pool whose worker is killed
hangs or fails every pending job at once, and cannot say which job the dead worker held.
Here every worker has its own pipe and runs one job at a time, so a death is pinned on
that job, which runs again (up to ``retries`` times) in a fresh worker while the others
go on. Processes are spawned, not forked: physics engines and torch do not survive a
fork. ``workers=1`` runs everything in this process, which is what debuggers want.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from ltl2pddl.backends.base import (
    ONE_CPU,
    RETRIES,
    BackendUnavailable,
    Job,
    Outcome,
    R,
    Resources,
    T,
    check_retries,
)
from ltl2pddl.errors import InputError

_SETUP_FAILED = "setup-failed"


class LocalBackend:
    """``workers`` spawned processes (or this one, for ``workers=1``)."""

    name = "local"

    def __init__(self, workers: int = 2) -> None:
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise InputError(f"workers must be a whole number of at least 1, got {workers!r}")
        self.workers = workers

    def run(self, job: Job[T, R], items: Sequence[T], *,
            setup: Callable[[], Any] | None = None, resources: Resources = ONE_CPU,
            retries: int = RETRIES) -> Iterator[Outcome[R]]:
        check_retries(retries)
        if not items:
            return iter(())
        if self.workers == 1:
            return _in_process(job, items, setup)
        return _Pool(job, items, setup, min(self.workers, len(items)), retries).outcomes()


def _in_process(job: Job[T, R], items: Sequence[T], setup: Callable[[], Any] | None
                ) -> Iterator[Outcome[R]]:
    state = setup() if setup is not None else None
    try:
        for index, item in enumerate(items):
            started = time.perf_counter()
            try:
                value = job(state, item)
            except Exception:  # noqa: BLE001 - a job's failure is its outcome
                yield Outcome(index, None, traceback.format_exc(),
                              seconds=time.perf_counter() - started)
                continue
            yield Outcome(index, value, seconds=time.perf_counter() - started)
    finally:
        _close(state)


def _close(state: Any) -> None:
    close = getattr(state, "close", None)
    if callable(close):
        close()


def _worker_main(conn: Connection, job: Job[Any, Any], setup: Callable[[], Any] | None
                 ) -> None:
    """A worker: build the warm state once, then run jobs as they come until told to stop
    (None). Ctrl-C reaches the whole process group; the parent stops the workers, instead
    of each printing its own traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        state = setup() if setup is not None else None
    except BaseException:  # noqa: BLE001 - the parent reports it, once
        conn.send((_SETUP_FAILED, traceback.format_exc()))
        return
    conn.send(("ready", None))
    try:
        while True:
            message = conn.recv()
            if message is None:
                return
            index, item = message
            started = time.perf_counter()
            reply: tuple[int, Any, str | None, float]
            try:
                reply = (index, job(state, item), None, time.perf_counter() - started)
            except Exception:  # noqa: BLE001 - a job's failure is its outcome
                reply = (index, None, traceback.format_exc(), time.perf_counter() - started)
            conn.send(reply)
    finally:
        _close(state)


@dataclass
class _Worker:
    process: Any
    conn: Connection
    ready: bool = False
    dead: bool = False
    index: int | None = None
    """The job it holds, if any."""


class _Pool:
    def __init__(self, job: Job[Any, Any], items: Sequence[Any],
                 setup: Callable[[], Any] | None, size: int, retries: int) -> None:
        self.job, self.items, self.setup = job, items, setup
        self.size, self.retries = size, retries
        self.context = multiprocessing.get_context("spawn")
        self.attempts = [0] * len(items)
        self.stillborn = 0
        """Workers that died before their setup finished: bounded, so a setup that always
        crashes is reported instead of restarted for ever."""

    def _start(self) -> _Worker:
        parent, child = self.context.Pipe()
        process = self.context.Process(target=_worker_main, args=(child, self.job, self.setup),
                                       daemon=True)
        process.start()
        child.close()
        return _Worker(process, parent)

    def outcomes(self) -> Iterator[Outcome[Any]]:
        todo = deque(range(len(self.items)))
        workers = [self._start() for _ in range(self.size)]
        left = len(self.items)
        try:
            while left:
                for worker in workers:
                    if worker.ready and worker.index is None and todo:
                        worker.index = todo.popleft()
                        self.attempts[worker.index] += 1
                        worker.conn.send((worker.index, self.items[worker.index]))
                busy = [w for w in workers if not w.ready or w.index is not None]
                wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
                for k, worker in enumerate(workers):
                    outcome = self._collect(worker, todo)
                    if outcome is not None:
                        left -= 1
                        yield outcome
                    if worker.dead:
                        if not worker.ready:
                            self.stillborn += 1
                            if self.stillborn > self.size * (self.retries + 1):
                                raise BackendUnavailable(
                                    "worker processes keep dying before their setup "
                                    f"finished ({_death(worker.process.exitcode)})")
                        worker.conn.close()
                        workers[k] = self._start()
        finally:
            self._stop(workers)

    def _collect(self, worker: _Worker, todo: deque[int]) -> Outcome[Any] | None:
        """The outcome ``worker`` delivered or died with, if it has; None otherwise. A
        worker found dead is marked so (its pipe reads EOF before its process is reaped)."""
        if not worker.dead and worker.conn.poll():
            try:
                message = worker.conn.recv()
            except (EOFError, OSError):
                worker.dead = True
            else:
                if message[0] == _SETUP_FAILED:
                    raise BackendUnavailable(
                        f"a worker could not start its job's setup:\n{message[1]}")
                if message[0] == "ready":
                    worker.ready = True
                    return None
                index, value, error, seconds = message
                worker.index = None
                return Outcome(index, value, error, self.attempts[index], seconds)
        if not worker.dead and worker.process.is_alive():
            return None
        worker.dead = True
        worker.process.join()
        if worker.index is None:
            return None
        index, worker.index = worker.index, None
        reason = _death(worker.process.exitcode)
        if self.attempts[index] > self.retries:
            return Outcome(index, None, reason, self.attempts[index])
        todo.appendleft(index)
        return None

    @staticmethod
    def _stop(workers: list[_Worker]) -> None:
        for worker in workers:
            if worker.process.is_alive():
                with contextlib.suppress(BrokenPipeError, OSError):
                    worker.conn.send(None)
        deadline = time.monotonic() + 5
        for worker in workers:
            worker.process.join(max(0.0, deadline - time.monotonic()))
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join()
            worker.conn.close()


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        why = " (out of memory?)" if -exitcode == signal.SIGKILL else ""
        return f"its worker process was killed by {name}{why}"
    return f"its worker process died with exit code {exitcode}"
