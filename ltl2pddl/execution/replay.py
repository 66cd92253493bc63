"""Plans run through the model, or in a world, with the automaton reading the labels."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction, State, Universe
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.ltl.liveness import AutomatonLike


@dataclass(frozen=True)
class Replay:
    """A plan run through the model with the automaton reading the labels."""

    states: tuple[State, ...]
    automaton_states: tuple[int, ...]
    accepted: bool
    failure: str = ""


def _run(
    automaton: AutomatonLike,
    init: State,
    actions: Iterable[GroundAction],
    step_fn: Callable[[State, GroundAction], tuple[State | None, str]],
    start: int | None = None,
) -> Replay:
    """Step the automaton along a trace; ``step_fn`` gives the successor, or None and why.
    ``start`` is an automaton state that has read ``L(init)`` already (see
    ``compile_product``)."""
    state = init
    q = automaton.step(automaton.initial, frozenset(init)) if start is None else start
    states, qs = [state], [q]
    for step, action in enumerate(actions, 1):
        nxt, why = step_fn(state, action)
        if nxt is None:
            return Replay(tuple(states), tuple(qs), False, f"step {step}: {action} {why}")
        state = nxt
        q = automaton.step(q, frozenset(state))
        states.append(state)
        qs.append(q)
    accepted = q in automaton.accepting
    return Replay(tuple(states), tuple(qs), accepted,
                  "" if accepted else f"the automaton ends in q{q}, which is not accepting")


def replay(
    model: LearnedModel,
    universe: Universe,
    init: State,
    automaton: AutomatonLike,
    actions: Iterable[GroundAction],
    start: int | None = None,
) -> Replay:
    """Check a plan independently of any planner: every step must be an applicable rule
    of the model, and the automaton (from ``start`` if given) must end accepting."""

    def through_model(state: State, action: GroundAction) -> tuple[State | None, str]:
        if not model.is_applicable(state, action, universe):
            return None, "is not applicable in the model"
        return model.predict(state, action, universe), ""

    return _run(automaton, init, actions, through_model, start)


def execute(
    world: SymbolicWorld,
    automaton: AutomatonLike,
    actions: Iterable[GroundAction],
    seed: int | None = None,
) -> Replay:
    """Run a plan in the world from ``reset(seed)`` with the automaton reading the labels
    the world produces — the check that counts, as the model may be wrong."""

    def in_world(_: State, action: GroundAction) -> tuple[State | None, str]:
        outcome = world.execute(action)
        return (outcome.state, "") if outcome.success else (None, "failed in the world")

    return _run(automaton, world.reset(seed=seed), actions, in_world)
