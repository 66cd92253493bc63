"""What every backend offers: run independent jobs, hand back each outcome as it finishes.

A batch of jobs (trajectories to collect, sweep jobs, planner calls) is a function and a
list of items. Each job is a pure function of its item, so a job whose worker died can be
run again and gives what it would have given the first time; that is what makes a retry
safe and the results the same on every backend. Jobs may need a warm worker (a simulator
that takes seconds to start): ``setup`` builds it once per worker, and the job function
receives it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Generic, Protocol, TypeVar

from ltl2pddl.errors import EngineError, InputError

T = TypeVar("T")
R = TypeVar("R")

RETRIES = 2
"""Times a job whose worker died is run again before it is recorded as failed."""


@dataclass(frozen=True)
class Resources:
    """What one job needs of a worker: the backend schedules by it (Ray reserves it; the
    local backend runs one job per worker process)."""

    cpus: float = 1.0
    memory_mb: int | None = None

    def __post_init__(self) -> None:
        if not self.cpus > 0:
            raise InputError(f"a job needs a positive number of CPUs, got {self.cpus}")
        if self.memory_mb is not None and self.memory_mb < 1:
            raise InputError(f"memory_mb must be at least 1, got {self.memory_mb}")


ONE_CPU = Resources()
"""The default: a job needs one CPU and says nothing of memory."""


@dataclass(frozen=True)
class Outcome(Generic[R]):
    """One job's end: its value, or why it failed (``error``) after ``attempts`` runs."""

    index: int
    """The job's position in the items given."""
    value: R | None
    error: str | None = None
    attempts: int = 1
    seconds: float = 0.0
    """The wall time of its last run, in the worker."""

    @property
    def ok(self) -> bool:
        return self.error is None


Job = Callable[[Any, T], R]
"""A job function: the worker's warm state (None without ``setup``) and an item."""


class Backend(Protocol):
    """Runs jobs and yields their outcomes in the order they finish.

    A job that raises is not retried (it is a pure function: it would raise again) and
    comes back with the exception as its ``error``; a job whose worker died (killed, out
    of memory, a crash in native code) runs again up to ``retries`` times, then comes back
    failed with the reason. Nothing is lost either way: every item yields one outcome.
    """

    name: str

    def run(self, job: Job[T, R], items: Sequence[T], *,
            setup: Callable[[], Any] | None = None, resources: Resources = ONE_CPU,
            retries: int = RETRIES) -> Iterator[Outcome[R]]: ...


class BackendUnavailable(EngineError):
    """The backend asked for is not installed or cannot start (the message says how)."""


class JobsFailed(EngineError):
    """Some jobs of a batch failed; the others finished and were kept."""

    def __init__(self, failures: Sequence[tuple[str, Outcome[Any]]], total: int,
                 hint: str = "") -> None:
        self.failures = tuple(failures)
        lines = [f"{len(self.failures)} of {total} jobs failed:"]
        for name, outcome in self.failures[:20]:
            tries = "" if outcome.attempts == 1 else f" (after {outcome.attempts} attempts)"
            lines.append(f"  {name}{tries}: {_first_line(outcome.error or '')}")
        if len(self.failures) > 20:
            lines.append(f"  ... and {len(self.failures) - 20} more")
        if hint:
            lines.append(hint)
        super().__init__("\n".join(lines))


def _first_line(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:300] if lines else "no reason given"


def check_retries(retries: int) -> int:
    if not isinstance(retries, int) or isinstance(retries, bool) or retries < 0:
        raise InputError(f"retries must be a whole number of at least 0, got {retries!r}")
    return retries


def stateless(function: Callable[[T], R]) -> Job[T, R]:
    """A job function of the item alone, for batches without a warm worker."""
    return _Stateless(function)


@dataclass(frozen=True)
class _Stateless(Generic[T, R]):
    function: Callable[[T], R]

    def __call__(self, state: Any, item: T, /) -> R:
        return self.function(item)
