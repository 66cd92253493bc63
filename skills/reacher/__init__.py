"""The Reacher (Xu & Fekri 2022, the paper's second domain): a planar two-link arm that
must visit five coloured balls, some only after others.

The symbols (``reacher_signature``, the 0-ary ``RedVisited()``/``AtRed()``/``GoToRed()``),
the ball layouts and the precedences are pure Python. The PyBullet side (``ReacherWorld``,
the ``SymbolicWorld``; ``ReacherGoalEnv``, the gymnasium env for the low level) is loaded
only when first asked for, so ``import skills.reacher`` stays light.
"""

from typing import TYPE_CHECKING, Any

from skills.reacher.layout import COLOURS, BallLayout, Precedences
from skills.reacher.symbols import (
    at_atom,
    goto,
    reacher_signature,
    reacher_successor,
    reacher_universe,
    visited_atom,
)

__all__ = ["COLOURS", "BallLayout", "Precedences", "at_atom", "goto", "reacher_signature",
           "reacher_successor", "reacher_universe", "visited_atom"]

if TYPE_CHECKING:
    from skills.reacher.env import ReacherGoalEnv as ReacherGoalEnv
    from skills.reacher.world import ReacherWorld as ReacherWorld


def __getattr__(name: str) -> Any:
    """Load the PyBullet modules on first use; they are not in ``__all__`` (a star import
    would load PyBullet)."""
    if name == "ReacherWorld":
        from skills.reacher.world import ReacherWorld

        return ReacherWorld
    if name == "ReacherGoalEnv":
        from skills.reacher.env import ReacherGoalEnv

        return ReacherGoalEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
