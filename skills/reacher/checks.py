"""Checking learned Reacher rules against the true semantics, on every state the world
can produce.

The Reacher is small enough to check a learned model exhaustively rather than on a
sample: five balls give at most 32 visited sets, each with at most six fingertip
positions, times five groundings. ``disagreements`` compares the model's prediction
with ``reacher_successor`` on all of them, as ``skills.blocks.symbolic_world`` does for
the blocks. ``true_rules`` prints the true rules in the learned model's notation, so a
benchmark can show them beside the learned ones.

Nothing here imports PyBullet.
"""

from __future__ import annotations

import itertools

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.symbols import GroundAction, State
from skills.reacher.layout import COLOURS, Precedences
from skills.reacher.symbols import (
    at_atom,
    goto,
    labels_of,
    reacher_signature,
    reacher_successor,
    reacher_universe,
    visited_atom,
)


def closed_visited_sets(precedences: Precedences) -> list[frozenset[str]]:
    """Every set of balls that contains the prerequisites of each of its balls, smallest
    first, then in colour order."""
    found = []
    for size in range(len(COLOURS) + 1):
        for balls in itertools.combinations(COLOURS, size):
            chosen = frozenset(balls)
            if all(set(precedences.prerequisites(b)) <= chosen for b in chosen):
                found.append(chosen)
    return found


def reachable_states(precedences: Precedences) -> list[State]:
    """Every labelled state the world can be in under ``precedences``.

    A visited set is *closed*: every visited ball's prerequisites are visited too, since
    a visit to a ball registers only once they are (``ReacherWorld``'s monitor). The
    fingertip is at none of the balls or at one visited ball (an ``AtX()`` registers with
    the visit). States with balls visited and the fingertip at none are included too:
    the labels pass through them between two balls, although a random walk only starts
    an operator there before its first visit, so checking them is stricter than the
    data asks.

    Visited sets that are not closed are left out on purpose. No world produces them, so
    no data can tell rules apart that differ only there: where red itself needs blue, a
    learned ``GoToGreen(): pre RedVisited()`` and the true ``pre RedVisited(),
    BlueVisited()`` (the transitive closure) agree on every state the world can produce
    and disagree only on "red visited, blue not", which never happens. Counting that as
    an error would demand what the world cannot teach.
    """
    states: list[State] = []
    for visited in closed_visited_sets(precedences):
        states.append(labels_of(visited, None))
        states.extend(labels_of(visited, c) for c in COLOURS if c in visited)
    return states


def groundings() -> list[GroundAction]:
    """The five ``GoToX()`` actions (each 0-ary operator has one grounding)."""
    return [goto(c) for c in COLOURS]


def disagreements(model: LearnedModel, precedences: Precedences
                  ) -> tuple[int, list[tuple[State, GroundAction]]]:
    """Check a learned model against the true semantics on every reachable state and
    grounding.

    Returns the number of (state, grounding) pairs checked and those where the model's
    prediction differs from ``reacher_successor`` (a failed operator is predicted as "no
    change"). An empty list means the rules are equivalent to the world's on every
    state it can produce, not just accurate on a sample.
    """
    universe = reacher_universe()
    actions = groundings()
    wrong: list[tuple[State, GroundAction]] = []
    checked = 0
    for state in reachable_states(precedences):
        for action in actions:
            want = reacher_successor(state, action, precedences)
            got = model.predict(state, action, universe)
            checked += 1
            if got != (state if want is None else want):
                wrong.append((state, action))
    return checked, wrong


def true_model(precedences: Precedences) -> LearnedModel:
    """The true rules as a model: one rule per ball, ``GoToX()`` requiring X's direct
    prerequisites visited, adding ``AtX()`` and ``XVisited()`` and deleting the other
    ``At`` atoms (a false one to no effect, as in PDDL). Already at X, the effect changes
    nothing, which is what the failed operator does, so no ``¬AtX()`` is needed."""
    rules = []
    for colour in COLOURS:
        action = goto(colour)
        pre = tuple(Literal(LiftedAtom(visited_atom(b).predicate))
                    for b in precedences.prerequisites(colour))
        effect = Effect(
            add=frozenset({LiftedAtom(at_atom(colour).predicate),
                           LiftedAtom(visited_atom(colour).predicate)}),
            delete=frozenset(LiftedAtom(at_atom(c).predicate) for c in COLOURS if c != colour),
        )
        rules.append(Rule(name=action.operator, operator=action.operator, parameters=(),
                          arity=0, precondition=pre, outcomes=(Outcome(effect),)))
    return LearnedModel(reacher_signature(), tuple(rules),
                        {"source": "true rules", "precedences": str(precedences)})


def true_rules(precedences: Precedences) -> list[str]:
    """The true rules in the paper's notation, one line per ball in colour order, as
    ``LearnedModel.format_rules`` prints learned ones: ``GoToGreen(): pre RedVisited();
    eff AtGreen(), GreenVisited(), ¬AtBlue(), ¬AtRed(), ¬AtWhite(), ¬AtYellow()``."""
    return true_model(precedences).format_rules().splitlines()
