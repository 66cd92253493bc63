"""The learned model Φ: rules that give the distribution of successors of (s, a)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltl2pddl.core.rules import LiftedOperator, StateIndex, successor_distribution
from ltl2pddl.core.symbols import GroundAction, Signature, State, Transition, Universe
from ltl2pddl.io.codec import (
    operator_from_json,
    operator_to_json,
    signature_from_json,
    signature_to_json,
)
from ltl2pddl.io.files import read_json, write_json

MODEL_FORMAT = "ltl2pddl.core.model"
MODEL_SCHEMA_VERSION = 1


def _specificity(op: LiftedOperator) -> tuple[int, int]:
    return (-len(op.precondition), -op.support)


@dataclass(frozen=True)
class LearnedModel:
    """A set of lifted rules over a signature.

    Rules of one operator are tried most specific first, so that a rule with an
    extra condition ("the room holds a key") wins over a more general one when the
    learner could not make them disjoint.
    """

    signature: Signature
    operators: tuple[LiftedOperator, ...]
    metadata: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    _by_operator: dict[str, tuple[LiftedOperator, ...]] = field(
        init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        # planners call predict() in their inner loop: sort each operator's rules once
        groups: dict[str, list[LiftedOperator]] = {}
        for rule in self.operators:
            groups.setdefault(rule.operator, []).append(rule)
        ordered = {op: tuple(sorted(rules, key=_specificity)) for op, rules in groups.items()}
        object.__setattr__(self, "_by_operator", ordered)

    def rules_for(self, operator: str) -> list[LiftedOperator]:
        return list(self._by_operator.get(operator, ()))

    def distribution(
        self, state: State, action: GroundAction, universe: Universe
    ) -> list[tuple[State, float]]:
        """Φ(· | s, a) as (successor, probability) pairs, most likely first."""
        return successor_distribution(self.rules_for(action.operator), state, action, universe)

    def applicable_actions(self, state: State, universe: Universe) -> list[GroundAction]:
        """The ground actions some rule allows in ``state``, in a fixed (sorted) order.

        Rules' preconditions are joined against the state rather than every grounding
        tried; bindings come from hashed sets, so the result is sorted to make searches
        over it the same in every run.
        """
        index = StateIndex(state, universe)
        found: set[GroundAction] = set()
        for rule in self.operators:
            for binding in rule.applicable_bindings(index):
                args = tuple(binding[v] for v, _ in rule.parameters[: rule.arity])
                found.add(GroundAction(rule.operator, args))
        return sorted(found)

    def is_applicable(self, state: State, action: GroundAction, universe: Universe) -> bool:
        """Whether some rule of ``action``'s operator fires (a planner may take it)."""
        index = StateIndex(state, universe)
        return any(next(r.bindings(index, action), None) is not None
                   for r in self.rules_for(action.operator))

    def predict(self, state: State, action: GroundAction, universe: Universe) -> State:
        """The most likely successor."""
        return self.distribution(state, action, universe)[0][0]

    def accuracy(self, transitions: Iterable[Transition], universe: Universe) -> float:
        """Fraction of transitions whose successor the model predicts exactly."""
        total = hits = 0
        for t in transitions:
            total += 1
            hits += self.predict(t.state, t.action, universe) == t.next_state
        return hits / total if total else 0.0

    def format_rules(self) -> str:
        lines = []
        for op in self.signature.operators:
            for rule in self.rules_for(op.name):
                lines.append(rule.format())
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        return {
            "signature": signature_to_json(self.signature),
            "operators": [operator_to_json(o) for o in self.operators],
            "metadata": self.metadata,
        }

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        return write_json(path, MODEL_FORMAT, MODEL_SCHEMA_VERSION, self.to_json(),
                          overwrite=overwrite)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> LearnedModel:
        return cls(
            signature=signature_from_json(data["signature"]),
            operators=tuple(operator_from_json(o) for o in data["operators"]),
            metadata=dict(data.get("metadata", {})),
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LearnedModel:
        return cls.from_json(read_json(path, MODEL_FORMAT, MODEL_SCHEMA_VERSION))

    def with_operators(self, operators: Sequence[LiftedOperator]) -> LearnedModel:
        return LearnedModel(self.signature, tuple(operators), dict(self.metadata))
