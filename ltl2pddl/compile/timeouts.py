"""The one error a compilation raises when the caller's time is up."""

from __future__ import annotations

from ltl2pddl.errors import TimeUp


class ProductTimeout(TimeUp):
    """Compiling the product ran past the caller's deadline."""


LARGE_AUTOMATON = 100
"""States past which an automaton, not the time limit, is the likely reason the time ran
out."""


def size_advice(states: int) -> str:
    """What to tell a user whose time ran out with an automaton of ``states`` states: to
    split the instruction only if the automaton is large, since a short limit is the
    likelier cause otherwise."""
    if states <= LARGE_AUTOMATON:
        return ""
    return "; an instruction whose automaton is this large is better split into smaller ones"
