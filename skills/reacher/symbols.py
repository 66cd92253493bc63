"""The Reacher's vocabulary (the paper's names) and its true semantics on labels.

Everything is 0-ary: the world has no objects, only five balls baked into the names
(``RedVisited()``, ``AtRed()``, ``GoToRed()``), as in the paper's table. So the
``Universe`` has no objects and each operator has exactly one grounding.

``reacher_successor`` states the rules once, independently of the simulator, so that it
can check both the PyBullet world (its random walks must follow it) and, later, learned
models (exhaustively over every labelled state).
"""

from __future__ import annotations

from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.errors import UnknownName
from skills.reacher.layout import COLOURS, Precedences, title


def visited_atom(colour: str) -> Atom:
    """``RedVisited()``: the ball was stopped at, with its prerequisites visited; stays true."""
    return Atom(f"{title(colour)}Visited")


def at_atom(colour: str) -> Atom:
    """``AtRed()``: the fingertip has stopped at the ball (a visit that counted) and not
    left its visit radius since."""
    return Atom(f"At{title(colour)}")


def goto(colour: str) -> GroundAction:
    """``GoToRed()``: drive the fingertip to the ball and stop there."""
    return GroundAction(f"GoTo{title(colour)}")


_GOAL_OF = {f"GoTo{title(c)}": c for c in COLOURS}


def goal_colour(action: GroundAction) -> str:
    """The ball a ``GoToX()`` action drives to; anything else is refused, naming the valid
    actions."""
    colour = _GOAL_OF.get(action.operator)
    if colour is None or action.args:
        raise UnknownName(f"unknown reacher action {action}; the actions are "
                          + ", ".join(f"{op}()" for op in _GOAL_OF))
    return colour


def reacher_signature() -> Signature:
    return Signature(
        "reacher",
        predicates=tuple(Predicate(visited_atom(c).predicate, ()) for c in COLOURS)
        + tuple(Predicate(at_atom(c).predicate, ()) for c in COLOURS),
        operators=tuple(OperatorSignature(goto(c).operator, ()) for c in COLOURS),
    )


def reacher_universe() -> Universe:
    """The signature with no objects: every atom and operator is 0-ary."""
    return Universe(reacher_signature(), ())


def labels_of(visited: frozenset[str] | set[str], at: str | None) -> State:
    atoms = {visited_atom(c) for c in visited}
    if at is not None:
        atoms.add(at_atom(at))
    return frozenset(atoms)


def expected_effect(state: State, colour: str) -> State:
    """What ``GoTo<colour>()`` must leave in the labels to have succeeded: the ball
    visited and the fingertip at it, at no other ball."""
    at_atoms = {at_atom(c) for c in COLOURS}
    return frozenset((state - at_atoms) | {visited_atom(colour), at_atom(colour)})


def reacher_successor(state: State, action: GroundAction,
                      precedences: Precedences) -> State | None:
    """The true semantics: the successor, or None when the operator fails (the ball is
    locked, its prerequisites not all visited, or the fingertip is already there)."""
    colour = goal_colour(action)
    if at_atom(colour) in state:
        return None
    visited = {c for c in COLOURS if visited_atom(c) in state}
    if not precedences.unlocked(colour, visited):
        return None
    return expected_effect(state, colour)


class ReacherLabels:
    """What a Reacher world shows the symbolic layer, from its ``visited`` balls and the
    ball the fingertip is ``at``: written once for the PyBullet world and its twin."""

    visited: frozenset[str]
    at: str | None

    def labels(self) -> State:
        return labels_of(self.visited, self.at)

    def local_actions(self) -> list[GroundAction]:
        """Every ball but the one the fingertip is at: the arm can set off for any of them."""
        return [goto(c) for c in COLOURS if c != self.at]

    def all_actions(self) -> list[GroundAction]:
        return [goto(c) for c in COLOURS]
