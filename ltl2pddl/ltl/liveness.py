"""What compilation needs of an automaton, and which of its states can still accept."""

from __future__ import annotations

from collections.abc import Sequence, Set
from typing import Protocol

from ltl2pddl.core.symbols import Atom

Guard = Sequence[Sequence[tuple[Atom, bool]]]


class AutomatonLike(Protocol):
    """What the compilation needs of an automaton (``ltl2pddl.ltl.Automaton`` has it)."""

    @property
    def initial(self) -> int: ...

    @property
    def accepting(self) -> Set[int]: ...

    @property
    def edges(self) -> Sequence[tuple[int, Guard, int]]: ...

    def step(self, state: int, labels: frozenset[Atom]) -> int: ...


def live_states(automaton: AutomatonLike) -> Set[int]:
    """States from which an accepting state is reachable in the automaton's graph. An
    automaton that knows them without listing its edges (``ConjunctionAutomaton``) says."""
    known: Set[int] | None = getattr(automaton, "live", None)
    if known is not None:
        return known
    backward: dict[int, set[int]] = {}
    for src, guard, dst in automaton.edges:
        if guard:
            backward.setdefault(dst, set()).add(src)
    live = set(automaton.accepting)
    frontier = list(live)
    while frontier:
        state = frontier.pop()
        for prev in backward.get(state, ()):
            if prev not in live:
                live.add(prev)
                frontier.append(prev)
    return frozenset(live)
