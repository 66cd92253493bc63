"""Breadth-first search over the explicit product of the model and the automaton.

It is the reference the compiled PDDL product is checked against: same traces
(applicable rules of the model, each taking its most likely outcome, as the
export does), same word convention (the automaton reads L(s0), then the label of
every successor), so the shortest plan lengths must agree.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction, State, Universe
from ltl2pddl.errors import EngineError
from ltl2pddl.ltl.liveness import AutomatonLike, live_states


class SearchLimitReached(EngineError):
    """The reachable product is larger than the state limit."""


@dataclass(frozen=True)
class SearchResult:
    plan: tuple[GroundAction, ...] | None
    expanded: int


def successors(
    model: LearnedModel, state: State, universe: Universe
) -> list[tuple[GroundAction, State]]:
    """Every applicable ground action of the model with its most likely successor."""
    return [(a, model.predict(state, a, universe))
            for a in model.applicable_actions(state, universe)]


def shortest_plan(
    model: LearnedModel,
    universe: Universe,
    init: State,
    automaton: AutomatonLike,
    state_limit: int = 1_000_000,
) -> SearchResult:
    """A shortest sequence of domain actions whose trace the automaton accepts, or None."""
    live = live_states(automaton)
    q0 = automaton.step(automaton.initial, frozenset(init))
    if q0 not in live:
        return SearchResult(None, 0)
    if q0 in automaton.accepting:
        return SearchResult((), 0)
    start = (q0, init)
    parent: dict[tuple[int, State], tuple[tuple[int, State], GroundAction] | None] = {start: None}
    queue = deque([start])
    expanded = 0
    while queue:
        node = queue.popleft()
        q, state = node
        expanded += 1
        for action, nxt in successors(model, state, universe):
            q2 = automaton.step(q, frozenset(nxt))
            if q2 not in live:
                continue
            child = (q2, nxt)
            if child in parent:
                continue
            parent[child] = (node, action)
            if q2 in automaton.accepting:
                return SearchResult(_path(parent, child), expanded)
            if len(parent) > state_limit:
                raise SearchLimitReached(
                    f"more than {state_limit} product states reachable; raise state_limit"
                )
            queue.append(child)
    return SearchResult(None, expanded)


def _path(
    parent: dict[tuple[int, State], tuple[tuple[int, State], GroundAction] | None],
    node: tuple[int, State],
) -> tuple[GroundAction, ...]:
    steps = []
    link = parent[node]
    while link is not None:
        node, action = link
        steps.append(action)
        link = parent[node]
    return tuple(reversed(steps))
