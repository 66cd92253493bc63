"""The one vocabulary for how a planning attempt ended, shared by every planner route.

UP engines, the planning worker, ``solve``, ``value_iteration``, the task checks and the
benchmarks all answer in these words. The members are strings, so CSV files, tables and
messages keep the plain words (``solved``, ``timeout`` ...) a user reads and greps for.
Nothing here imports unified-planning: ``from_up`` reads UP's status by name.
"""

from __future__ import annotations

from enum import Enum
from typing import Any

from ltl2pddl.errors import UnknownName


class PlanStatus(str, Enum):
    """How a planning attempt ended; only ``SOLVED`` comes with a plan that was checked."""

    SOLVED = "solved"
    """A plan that UP's PlanValidator (or the model's replay) accepts."""
    UNSOLVABLE = "unsolvable"
    """The engine proved (or, if incomplete, believes) that no plan exists."""
    TIMEOUT = "timeout"
    MEMOUT = "memout"
    """The process ran out of memory."""
    TOO_LARGE = "too-large"
    """An explicit-state planner reached its own state limit (not the memory limit)."""
    ERROR = "error"
    """The engine failed or refused the problem; the message says why."""
    INVALID = "invalid"
    """The engine returned a plan that a check rejected: worse than no answer."""

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    @property
    def decided(self) -> bool:
        """The attempt answered the task (a plan, or none exists); the others say nothing
        about the task, only about the engine or its limits."""
        return self in (PlanStatus.SOLVED, PlanStatus.UNSOLVABLE)

    @classmethod
    def from_up(cls, status: Any) -> PlanStatus:
        """Our word for a ``PlanGenerationResultStatus``; anything unexpected is an error."""
        return _FROM_UP.get(getattr(status, "name", str(status)), cls.ERROR)

    @classmethod
    def parse(cls, word: str) -> PlanStatus:
        """The member for a word read back from a worker reply or a CSV file."""
        try:
            return cls(word)
        except ValueError:
            raise UnknownName(f"unknown plan status {word!r}; known: "
                              f"{', '.join(s.value for s in cls)}") from None


_FROM_UP = {
    "SOLVED_SATISFICING": PlanStatus.SOLVED,
    "SOLVED_OPTIMALLY": PlanStatus.SOLVED,
    "UNSOLVABLE_PROVEN": PlanStatus.UNSOLVABLE,
    "UNSOLVABLE_INCOMPLETELY": PlanStatus.UNSOLVABLE,
    "TIMEOUT": PlanStatus.TIMEOUT,
    "MEMOUT": PlanStatus.MEMOUT,
}
