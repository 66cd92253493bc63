"""``--backend ray``: the jobs as Ray tasks, or on Ray actors where they need a warm worker.

It joins the cluster at ``RAY_ADDRESS`` (or the ``address`` given), or starts a local Ray
when there is none. Jobs without ``setup`` are tasks, each reserving its ``Resources``;
jobs with one run on actors, one per slot the cluster has room for, each building its
warm state (a simulator) once. Ray's own retries are off: a task or actor that dies is
resubmitted here, so that a death is counted against its job, the same as on the local
backend, and a job that raises is not retried. The nodes must be able to import
ltl2pddl (``pip install 'ltl2pddl[ray]'`` on each, or a Ray ``runtime_env``).
"""

from __future__ import annotations

import os
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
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

INSTALL = "pip install 'ltl2pddl[ray]'"


def _ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise BackendUnavailable(f"--backend ray needs Ray, which is not installed: {INSTALL} "
                                 "(or pip install ray)") from exc
    return ray


class RayBackend:
    """Ray tasks and actors on the cluster at ``address`` / ``RAY_ADDRESS``, or a local
    Ray of ``num_cpus`` CPUs (all of this machine's when None) when there is none."""

    name = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None,
                 connect_seconds: float | None = None) -> None:
        ray = _ray()
        if not ray.is_initialized():
            address = address or os.environ.get("RAY_ADDRESS") or None
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address:
                reachable(address, connect_timeout() if connect_seconds is None
                          else connect_seconds)
            try:
                if address:
                    ray.init(address=address, **options)
                else:
                    ray.init(num_cpus=num_cpus, **options)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                where = f"the Ray cluster at {address}" if address else "a local Ray"
                raise BackendUnavailable(f"could not start or join {where}: {exc}") from exc
        self.ray = ray

    def run(self, job: Job[T, R], items: Sequence[T], *,
            setup: Callable[[], Any] | None = None, resources: Resources = ONE_CPU,
            retries: int = RETRIES) -> Iterator[Outcome[R]]:
        check_retries(retries)
        if not items:
            return iter(())
        options: dict[str, Any] = {"num_cpus": resources.cpus}
        if resources.memory_mb is not None:
            options["memory"] = resources.memory_mb * 1024 * 1024
        if setup is None:
            return self._tasks(job, items, options, retries)
        return self._actors(job, items, setup, options, retries)

    def _tasks(self, job: Job[T, R], items: Sequence[T], options: dict[str, Any],
               retries: int) -> Iterator[Outcome[R]]:
        ray = self.ray
        remote = ray.remote(_run_task).options(max_retries=0, **options)
        attempts = [0] * len(items)
        pending: dict[Any, int] = {}

        def submit(index: int) -> None:
            attempts[index] += 1
            pending[remote.remote(job, items[index])] = index

        for index in range(len(items)):
            submit(index)
        try:
            while pending:
                (ref,), _ = ray.wait(list(pending), num_returns=1)
                index = pending.pop(ref)
                try:
                    value, error, seconds = ray.get(ref)
                except ray.exceptions.RayError as exc:  # the worker died under the job
                    if attempts[index] <= retries:
                        submit(index)
                        continue
                    yield Outcome(index, None, _reason(exc), attempts[index])
                    continue
                yield Outcome(index, value, error, attempts[index], seconds)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def _actors(self, job: Job[T, R], items: Sequence[T], setup: Callable[[], Any],
                options: dict[str, Any], retries: int) -> Iterator[Outcome[R]]:
        ray = self.ray
        slots = int(ray.cluster_resources().get("CPU", 1) // options["num_cpus"])
        actor_class = ray.remote(_Warm).options(max_restarts=0, **options)
        size = max(1, min(len(items), slots))
        idle = deque(actor_class.remote(setup) for _ in range(size))
        served: set[Any] = set()
        stillborn = 0
        attempts = [0] * len(items)
        todo = deque(range(len(items)))
        running: dict[Any, tuple[Any, int]] = {}
        try:
            while todo or running:
                while idle and todo:
                    actor, index = idle.popleft(), todo.popleft()
                    attempts[index] += 1
                    running[actor.call.remote(job, items[index])] = (actor, index)
                (ref,), _ = ray.wait(list(running), num_returns=1)
                actor, index = running.pop(ref)
                try:
                    value, error, seconds = ray.get(ref)
                except ray.exceptions.RayError as exc:  # the actor died under the job
                    ray.kill(actor)
                    if actor not in served:
                        stillborn += 1
                        if stillborn > size * (retries + 1):
                            raise BackendUnavailable(
                                f"Ray actors keep dying before serving a job: {_reason(exc)}"
                            ) from exc
                    idle.append(actor_class.remote(setup))
                    if attempts[index] <= retries:
                        todo.appendleft(index)
                        continue
                    yield Outcome(index, None, _reason(exc), attempts[index])
                    continue
                served.add(actor)
                idle.append(actor)
                yield Outcome(index, value, error, attempts[index], seconds)
        finally:
            for actor in list(idle) + [a for a, _ in running.values()]:
                ray.kill(actor)


CONNECT_SECONDS = 30.0
"""How long a cluster's address is tried before the backend gives up: Ray itself retries
an unreachable one for ever, a warning every 5 s."""

CONNECT_VARIABLE = "LTL2PDDL_RAY_CONNECT_TIMEOUT"
"""Seconds to try a cluster's address instead (``--ray-connect-timeout`` sets it)."""


def connect_timeout() -> float:
    """``CONNECT_VARIABLE`` if set (a number of seconds, at least 0), else ``CONNECT_SECONDS``."""
    text = os.environ.get(CONNECT_VARIABLE, "").strip()
    if not text:
        return CONNECT_SECONDS
    try:
        seconds = float(text)
    except ValueError:
        seconds = -1.0
    if not 0 <= seconds < float("inf"):
        raise BackendUnavailable(f"{CONNECT_VARIABLE}={text!r}: expected a number of seconds, "
                                 f"at least 0")
    return seconds


def reachable(address: str, seconds: float) -> None:
    """Wait up to ``seconds`` until something listens at ``address`` (``host:port``, or a
    Ray Client's ``ray://host[:port]``); refuse it after that, naming it. ``auto`` and
    other forms Ray resolves itself are left to Ray."""
    import socket

    target = address.removeprefix("ray://")
    host, colon, port_text = target.rpartition(":")
    if not colon:
        host, port_text = (target, "10001") if address.startswith("ray://") else ("", "")
    if not host or not port_text.isdigit():
        return
    port = int(port_text)
    deadline = time.monotonic() + seconds
    while True:
        try:
            with socket.create_connection((host.strip("[]"), port),
                                          timeout=max(0.1, min(2.0, seconds))):
                return
        except OSError as exc:
            if time.monotonic() >= deadline:
                raise BackendUnavailable(
                    f"no Ray cluster answers at {address} (RAY_ADDRESS), tried for "
                    f"{seconds:g} s: {exc.strerror or exc}; start one there (`ray start "
                    f"--head`), fix the address, or unset RAY_ADDRESS for a local Ray "
                    f"(--ray-connect-timeout sets the wait)") from None
        time.sleep(min(1.0, max(0.0, deadline - time.monotonic())))


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else 'no message'}"


def _timed(job: Job[Any, Any], state: Any, item: Any) -> tuple[Any, str | None, float]:
    started = time.perf_counter()
    try:
        return job(state, item), None, time.perf_counter() - started
    except Exception:  # noqa: BLE001 - a job's failure is its outcome, not the worker's
        return None, traceback.format_exc(), time.perf_counter() - started


def _run_task(job: Job[Any, Any], item: Any) -> tuple[Any, str | None, float]:
    return _timed(job, None, item)


class _Warm:
    """An actor holding one warm state (a simulator) for the jobs sent to it."""

    def __init__(self, setup: Callable[[], Any]) -> None:
        self.state = setup()

    def call(self, job: Job[Any, Any], item: Any) -> tuple[Any, str | None, float]:
        return _timed(job, self.state, item)
