"""The hypothesis space of preconditions: candidate lifted literals and their truth values.

Weights are shared across groundings because the features are *lifted*: the same
column ``Connect(X,Y)`` is read off every example under that example's binding.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from learners.effects import fresh_name
from ltl2pddl.core.rules import LiftedAtom, Literal, StateIndex
from ltl2pddl.core.symbols import Signature


@dataclass(frozen=True)
class FeatureSpace:
    """Candidate positive literals over a rule's variables; negations are implicit."""

    parameters: tuple[tuple[str, str], ...]
    literals: tuple[Literal, ...]

    def __len__(self) -> int:
        return len(self.literals)

    def row(self, index: StateIndex, binding: Mapping[str, str]) -> np.ndarray:
        return np.fromiter(
            (lit.holds(index, binding) for lit in self.literals), dtype=np.float32,
            count=len(self.literals),
        )


def _compatible(signature: Signature, var_type: str, arg_type: str) -> bool:
    return signature.is_subtype(var_type, arg_type) or signature.is_subtype(arg_type, var_type)


def build_feature_space(
    signature: Signature, parameters: Sequence[tuple[str, str]], existential: bool = True
) -> FeatureSpace:
    """All type-consistent atoms over ``parameters``, plus ``∃Z`` atoms with one free slot.

    Existential atoms let a rule say "the room holds no key" (``¬∃C RoomHasKey(X,C)``),
    which is what keeps the rules of one operator from overlapping.
    """
    names = [v for v, _ in parameters]
    types = dict(parameters)
    z = fresh_name("Z", names)
    literals: list[Literal] = []
    seen: set[tuple[str, tuple[str, ...]]] = set()
    for pred in signature.predicates:
        slots = [
            [v for v in names if _compatible(signature, types[v], t)] for t in pred.types
        ]
        for args in itertools.product(*slots):
            literals.append(Literal(LiftedAtom(pred.name, tuple(args))))
        if not existential or pred.arity == 0:
            continue
        for pos, arg_type in enumerate(pred.types):
            others = slots[:pos] + slots[pos + 1 :]
            for rest in itertools.product(*others):
                args = (*rest[:pos], z, *rest[pos:])
                key = (pred.name, tuple(args))
                if key in seen:
                    continue
                seen.add(key)
                literals.append(Literal(LiftedAtom(pred.name, tuple(args)), True, ((z, arg_type),)))
    return FeatureSpace(tuple(parameters), tuple(literals))
