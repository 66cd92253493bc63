"""Operator learning from transitions: effect clustering plus a logic-network precondition learner.

``learn_model`` is the entry point; torch is imported only when the logic network
trains, so the intersect baseline runs without it. ``learn_model`` itself is loaded on
first use: the command line reads ``LNNConfig``'s defaults for its options, and that
should not cost numpy and the whole learner on every ``ltl2pddl --help``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from learners.config import METHODS, LNNConfig

if TYPE_CHECKING:
    from learners.api import learn_model

__all__ = ["METHODS", "LNNConfig", "learn_model"]


def __getattr__(name: str) -> object:
    if name == "learn_model":
        from learners.api import learn_model

        return learn_model
    raise AttributeError(f"module 'learners' has no attribute {name!r}")
