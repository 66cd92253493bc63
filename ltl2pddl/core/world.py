"""The interface between an environment and the symbolic layer.

Learners collect data through it, and plans are executed through it, so the Room
grid, PyBullet blocks and a PDDL simulator all look the same from above. A world may
hold a resource (a physics client, a simulator), so it is closed when done with:
``with make_world() as world:`` or ``world.close()``; ``WorldBase`` supplies the
context-manager half.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Protocol, Self, runtime_checkable

from ltl2pddl.core.symbols import GroundAction, State, Universe


@dataclass(frozen=True)
class ExecutionResult:
    """What executing one ground operator did.

    ``success`` is False when the operator could not do what it names; the world is
    then restored to the state before the attempt (the paper's convention), so
    ``state`` equals the state before. ``cost`` is the low-level effort (steps).

    ``disturbed`` is the world's own report that the outcome is not the operator's
    doing: a skill that slipped where the operator's conditions held (the world knows
    its controller failed, not the rule), or someone else moving things after it. A
    surprise so reported is replanned from but not learned from: an adapting run
    (``execution.follow``) must not teach the model that the world is otherwise.
    """

    state: State
    success: bool
    cost: float = 1.0
    disturbed: bool = False


@runtime_checkable
class SymbolicWorld(Protocol):
    """A world seen through its labelling function L(s) and its operators."""

    @property
    def universe(self) -> Universe: ...

    def reset(self, seed: int | None = None) -> State:
        """Start a new episode and return L(s0)."""
        ...

    def labels(self) -> State:
        """L(s) of the current low-level state."""
        ...

    def local_actions(self) -> list[GroundAction]:
        """The groundings the agent's skills can attempt from where it is now."""
        ...

    def all_actions(self) -> list[GroundAction]:
        """Every grounding the agent's skills could be asked to attempt, anywhere.

        For a PDDL world that is every type-consistent grounding; for Room it is
        every ordered pair of neighbouring rooms (a controller exists per direction).
        Random exploration samples from it so the data shows operators that fail
        because the agent is in the wrong place.
        """
        ...

    def execute(self, action: GroundAction) -> ExecutionResult:
        """Run the skill for ``action``; restore the world if it fails."""
        ...

    def close(self) -> None:
        """Release what the world holds (a physics client, a simulator).

        Closing twice is harmless; using the world after closing it is not supported.
        """
        ...

    def __enter__(self) -> Self: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...


class WorldBase:
    """The context-manager half of ``SymbolicWorld``, written once for every world.

    ``with World() as world:`` calls ``close()`` on the way out, also when the block
    raises. This ``close`` has nothing to release; worlds holding something (a physics
    client, a simulator) override it, idempotently as the protocol asks.
    """

    def close(self) -> None:
        """Nothing to release by default."""

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


@runtime_checkable
class RenderedWorld(Protocol):
    """A world that draws itself: ``render()`` an RGB array, and a ``recorder`` slot that,
    when set, receives frames while skills run (how ``ltl2pddl run --gif`` films)."""

    recorder: Callable[[Any], None] | None

    def render(self) -> Any: ...
