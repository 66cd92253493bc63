"""Symbolic block stacking: the paper's third domain without physics.

The rules are the ones the PyBullet world will show: ``Pick(X)`` lifts a block with
nothing on it while the gripper is empty, ``Place(X,Y)`` puts the held block on a
block with nothing on it, ``PutOnTable(X)`` puts it on the table. A failed operator
changes nothing. Used to generate planning instances of growing size (3 to 20
blocks) and as a fast source of transitions for the learners.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.core.world import ExecutionResult, WorldBase
from ltl2pddl.errors import InputError, UnknownName

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel

COLOURS = ("red", "blue", "green", "yellow", "purple", "orange", "cyan", "pink")


def blocks_signature() -> Signature:
    return Signature(
        "blocks",
        predicates=(
            Predicate("On", ("block", "block")),
            Predicate("OnTable", ("block",)),
            Predicate("TopEmpty", ("block",)),
            Predicate("Holding", ("block",)),
            Predicate("GripperEmpty", ()),
        ),
        operators=(
            OperatorSignature("Pick", (("X", "block"),)),
            OperatorSignature("Place", (("X", "block"), ("Y", "block"))),
            OperatorSignature("PutOnTable", (("X", "block"),)),
        ),
        type_parents=(("object", None), ("block", "object")),
    )


def blocks_successor(state: State, action: GroundAction) -> State | None:
    """The true semantics on labels: the successor, or None when the precondition fails.

    Stated once, independently of ``BlocksWorld``'s towers, so it can check both the
    PyBullet skills (their success test) and learned models (exhaustively).
    """
    name, args = action.operator, action.args
    if name == "Pick":
        (x,) = args
        if Atom("GripperEmpty") not in state or Atom("TopEmpty", (x,)) not in state:
            return None
        below = [a for a in state if a.predicate == "On" and a.args[0] == x]
        on_table = Atom("OnTable", (x,))
        if not below and on_table not in state:
            return None
        out = set(state) - {Atom("GripperEmpty"), Atom("TopEmpty", (x,)), on_table}
        out -= set(below)
        out |= {Atom("Holding", (x,))} | {Atom("TopEmpty", (a.args[1],)) for a in below}
        return frozenset(out)
    if name == "Place":
        x, y = args
        if x == y or Atom("Holding", (x,)) not in state or Atom("TopEmpty", (y,)) not in state:
            return None
        out = set(state) - {Atom("Holding", (x,)), Atom("TopEmpty", (y,))}
        out |= {Atom("On", (x, y)), Atom("TopEmpty", (x,)), Atom("GripperEmpty")}
        return frozenset(out)
    if name == "PutOnTable":
        (x,) = args
        if Atom("Holding", (x,)) not in state:
            return None
        out = set(state) - {Atom("Holding", (x,))}
        out |= {Atom("OnTable", (x,)), Atom("TopEmpty", (x,)), Atom("GripperEmpty")}
        return frozenset(out)
    raise UnknownName(f"unknown blocks operator {name!r}")


def reachable_states(n: int) -> list[State]:
    """Every labelled state of ``n`` blocks (towers, possibly one block held), by search
    from all-on-table with ``blocks_successor``; sorted for a stable order."""
    world = BlocksWorld(n)
    start = _all_on_table(world.names)
    actions = world.all_actions()
    seen = {start}
    frontier = [start]
    while frontier:
        state = frontier.pop()
        for action in actions:
            nxt = blocks_successor(state, action)
            if nxt is not None and nxt not in seen:
                seen.add(nxt)
                frontier.append(nxt)
    return sorted(seen, key=lambda s: sorted(map(str, s)))


def _all_on_table(names: tuple[str, ...]) -> State:
    atoms = {Atom("GripperEmpty")}
    for b in names:
        atoms |= {Atom("OnTable", (b,)), Atom("TopEmpty", (b,))}
    return frozenset(atoms)


def block_names(n: int) -> tuple[str, ...]:
    """Colour names for up to eight blocks (as the PyBullet cubes), b1..bn beyond."""
    if n <= len(COLOURS):
        return COLOURS[:n]
    return tuple(f"b{i}" for i in range(1, n + 1))


@dataclass
class BlocksWorld(WorldBase):
    """A SymbolicWorld of ``n`` blocks; ``reset(seed)`` draws random towers.

    Pure Python state, so ``close`` (from ``WorldBase``) has nothing to release.
    """

    n: int = 4

    def __post_init__(self) -> None:
        if not 2 <= self.n <= 50:
            raise InputError(f"blocks world needs 2..50 blocks, got {self.n}")
        self.names = block_names(self.n)
        self._universe = Universe(blocks_signature(), tuple(Object(b, "block")
                                                              for b in self.names))
        self.towers: list[list[str]] = [[b] for b in self.names]
        self.held: str | None = None

    @property
    def universe(self) -> Universe:
        return self._universe

    def reset(self, seed: int | None = None) -> State:
        rng = random.Random(seed)
        order = list(self.names)
        rng.shuffle(order)
        self.towers, self.held = [], None
        for block in order:
            if self.towers and rng.random() < 0.5:
                rng.choice(self.towers).append(block)
            else:
                self.towers.append([block])
        return self.labels()

    def labels(self) -> State:
        atoms = {Atom("GripperEmpty")} if self.held is None else {Atom("Holding", (self.held,))}
        for tower in self.towers:
            atoms.add(Atom("OnTable", (tower[0],)))
            atoms.update(Atom("On", (a, b)) for b, a in zip(tower, tower[1:], strict=False))
            atoms.add(Atom("TopEmpty", (tower[-1],)))
        return frozenset(atoms)

    def local_actions(self) -> list[GroundAction]:
        if self.held is None:
            return [GroundAction("Pick", (t[-1],)) for t in self.towers]
        tops = [GroundAction("Place", (self.held, t[-1])) for t in self.towers]
        return tops + [GroundAction("PutOnTable", (self.held,))]

    def all_actions(self) -> list[GroundAction]:
        sig = self._universe.signature
        return [g for op in sig.operators for g in self._universe.groundings(op)]

    def execute(self, action: GroundAction) -> ExecutionResult:
        before = self.labels()
        ok = self._apply(action)
        return ExecutionResult(self.labels() if ok else before, ok, 1.0)

    def _apply(self, action: GroundAction) -> bool:
        name, args = action.operator, action.args
        if name == "Pick":
            (x,) = args
            tower = next((t for t in self.towers if t[-1] == x), None)
            if self.held is not None or tower is None:
                return False
            tower.pop()
            if not tower:
                self.towers.remove(tower)
            self.held = x
            return True
        if name == "Place":
            x, y = args
            tower = next((t for t in self.towers if t[-1] == y), None)
            if self.held != x or tower is None or x == y:
                return False
            tower.append(x)
            self.held = None
            return True
        if name == "PutOnTable":
            (x,) = args
            if self.held != x:
                return False
            self.towers.append([x])
            self.held = None
            return True
        raise UnknownName(f"unknown blocks operator {name!r}")


def disagreements(model: LearnedModel, n: int = 4) -> tuple[int, list[tuple[State, GroundAction]]]:
    """Check a learned model against the true semantics on every state and grounding.

    Returns the number of (state, grounding) pairs checked and those where the model's
    prediction differs (a failed operator is predicted as "no change"). An empty list
    means the rules are equivalent to the world's on ``n`` blocks, not just accurate on
    a sample.
    """
    world = BlocksWorld(n)
    actions = world.all_actions()
    wrong: list[tuple[State, GroundAction]] = []
    checked = 0
    for state in reachable_states(n):
        for action in actions:
            want = blocks_successor(state, action)
            got = model.predict(state, action, world.universe)
            checked += 1
            if got != (state if want is None else want):
                wrong.append((state, action))
    return checked, wrong
