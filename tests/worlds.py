"""Small worlds written for the tests: a corridor whose steps succeed at random."""

from __future__ import annotations

import random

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
from ltl2pddl.core.world import ExecutionResult


class Corridor:
    """Five cells in a row. A step moves with probability ``move``, loses the agent for
    good (no ``At`` anywhere) with ``lose``, and otherwise does nothing."""

    def __init__(self, move: float, lose: float = 0.0, seed: int = 0) -> None:
        cells = [f"c{i}" for i in range(1, 6)]
        sig = Signature(
            "corridor",
            predicates=(Predicate("At", ("cell",)), Predicate("Adj", ("cell", "cell"))),
            operators=(OperatorSignature("Step", (("X", "cell"), ("Y", "cell"))),),
            type_parents=(("object", None), ("cell", "object")),
        )
        self.universe = Universe(sig, tuple(Object(c, "cell") for c in cells))
        pairs = list(zip(cells, cells[1:], strict=False))
        self.adj = set(pairs) | {(b, a) for a, b in pairs}
        self.move, self.lose = move, lose
        self.rng = random.Random(seed)
        self.at: str | None = "c1"

    def labels(self) -> State:
        atoms = {Atom("Adj", p) for p in self.adj}
        if self.at is not None:
            atoms.add(Atom("At", (self.at,)))
        return frozenset(atoms)

    def reset(self, seed: int | None = None) -> State:
        self.at = "c1"
        return self.labels()

    def local_actions(self) -> list[GroundAction]:
        return [GroundAction("Step", (self.at, b)) for a, b in sorted(self.adj) if a == self.at]

    def all_actions(self) -> list[GroundAction]:
        return self.universe.groundings(self.universe.signature.operators[0])

    def execute(self, action: GroundAction) -> ExecutionResult:
        x, y = action.args
        if self.at == x and (x, y) in self.adj:
            r = self.rng.random()
            if r < self.move:
                self.at = y
                return ExecutionResult(self.labels(), True, 1.0)
            if r < self.move + self.lose:
                self.at = None
                return ExecutionResult(self.labels(), True, 1.0)
        return ExecutionResult(self.labels(), False, 1.0)
