"""Operator learning from transitions: effect clustering plus a logic-network precondition learner.

``learn_model`` is the entry point; torch is imported only when the logic network
trains, so the intersect baseline runs without it.
"""

from learners.api import METHODS, learn_model

__all__ = ["METHODS", "learn_model"]
