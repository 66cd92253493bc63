"""Job functions for the backend tests: at module level, so spawned processes and Ray
workers import them by name."""

from __future__ import annotations

import os
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def square_unless_three(state: Any, x: int) -> int:
    if x == 3:
        raise ValueError("three is not allowed here")
    return x * x


@dataclass(frozen=True)
class DieOnce:
    """Kills its own worker the first time it meets ``victim`` (a marker file says it
    did), as the kernel's OOM killer would: no exception, the process is gone."""

    folder: Path
    victim: int

    def __call__(self, state: Any, x: int) -> int:
        marker = self.folder / f"died-{x}"
        if x == self.victim:
            try:
                marker.touch(exist_ok=False)
            except FileExistsError:
                pass
            else:
                os.kill(os.getpid(), signal.SIGKILL)
        return x + 100


def always_die(state: Any, x: int) -> int:
    os.kill(os.getpid(), signal.SIGKILL)
    return x


@dataclass
class Warm:
    """A stand-in for a simulator: slow to start, so built once per worker."""

    pid: int
    started: Path

    def close(self) -> None:
        pass


@dataclass(frozen=True)
class MakeWarm:
    folder: Path

    def __call__(self) -> Warm:
        started = self.folder / f"setup-{os.getpid()}"
        with started.open("a") as log:  # a second setup in one worker would add a line
            log.write("setup\n")
        return Warm(os.getpid(), started)


def where(state: Warm, x: int) -> tuple[int, int]:
    return x, state.pid


@dataclass(frozen=True)
class Numbered:
    name: str
    seed: int

    @property
    def key(self) -> str:
        return f"{self.name}_seed={self.seed}"


@dataclass(frozen=True)
class FailFor:
    """Sweep rows, except for the jobs named in ``bad`` (a file, so a test can mend it
    between two runs)."""

    bad: Path

    def __call__(self, job: Numbered) -> list[dict[str, Any]]:
        if job.name in self.bad.read_text().split():
            raise RuntimeError(f"{job.name} is broken")
        return [{"name": job.name, "seed": job.seed, "value": job.seed * 7}]
