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

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        ray = _ray()
        if not ray.is_initialized():
            address = address or os.environ.get("RAY_ADDRESS") or None
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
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
