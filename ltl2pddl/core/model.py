"""The learned model Φ: rules that give the distribution of successors of (s, a)."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltl2pddl.core.rules import Rule, StateIndex, successor_distribution
from ltl2pddl.core.symbols import GroundAction, Signature, State, Transition, Universe
from ltl2pddl.io.codec import (
    rule_from_json,
    rule_to_json,
    signature_from_json,
    signature_to_json,
)
from ltl2pddl.io.files import FileFormatError, read_json, write_json
from ltl2pddl.io.validate import as_list, as_metadata, as_object, required, sub

# The format tag names the kind of file, not the module that writes it: it stays when
# code moves. Version 2 renamed the list of rules from "operators" to "rules"; version 1
# files are still read.
MODEL_FORMAT = "ltl2pddl.model"
MODEL_SCHEMA_VERSION = 2
_OLDER_SCHEMAS = (1,)


def _specificity(rule: Rule) -> tuple[int, int]:
    return (-len(rule.precondition), -rule.support)


@dataclass(frozen=True)
class LearnedModel:
    """A set of lifted rules over a signature.

    Rules of one operator are tried most specific first, so that a rule with an
    extra condition ("the room holds a key") wins over a more general one when the
    learner could not make them disjoint.
    """

    signature: Signature
    rules: tuple[Rule, ...]
    metadata: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    trial_order: tuple[str, ...] | None = field(default=None, compare=False, hash=False)
    """Rule names in the order they are tried, where a model derived from another keeps
    the other's (``core.invariants`` drops literals, which would reorder by specificity);
    None: most specific first. Not saved."""
    _by_operator: dict[str, tuple[Rule, ...]] = field(
        init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        # planners call predict() in their inner loop: sort each operator's rules once
        groups: dict[str, list[Rule]] = {}
        for rule in self.rules:
            groups.setdefault(rule.operator, []).append(rule)
        if self.trial_order is None:
            ordered = {op: tuple(sorted(rules, key=_specificity))
                       for op, rules in groups.items()}
        else:
            rank = {name: i for i, name in enumerate(self.trial_order)}
            ordered = {op: tuple(sorted(rules, key=lambda r: rank[r.name]))
                       for op, rules in groups.items()}
        object.__setattr__(self, "_by_operator", ordered)

    def rules_for(self, operator: str) -> list[Rule]:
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
        for rule in self.rules:
            for binding in rule.applicable_bindings(index):
                args = tuple(binding[v] for v, _ in rule.parameters[: rule.arity])
                found.add(GroundAction(rule.operator, args))
        return sorted(found)

    def is_applicable(self, state: State, action: GroundAction, universe: Universe) -> bool:
        """Whether some rule of ``action``'s operator fires (a planner may take it)."""
        index = StateIndex(state, universe)
        return any(next(r.bindings(index, action), None) is not None
                   for r in self.rules_for(action.operator))

    def monotone_predicates(self) -> frozenset[str]:
        """Predicates that no rule deletes: once true, true for good (they order nothing in
        an instruction, and PDDL3's ``sometime-before`` reads them as the user meant)."""
        deleted = {a.predicate for r in self.rules for o in r.outcomes for a in o.effect.delete}
        return frozenset(p.name for p in self.signature.predicates) - deleted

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

    def format_rules(self, kept: bool = True) -> str:
        """One rule a line (``Rule.format``; ``kept=False`` counts the literals kept for
        safety rather than listing them)."""
        lines = []
        for op in self.signature.operators:
            for rule in self.rules_for(op.name):
                lines.append(rule.format(kept))
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        return {
            "signature": signature_to_json(self.signature),
            "rules": [rule_to_json(r) for r in self.rules],
            "metadata": self.metadata,
        }

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        return write_json(path, MODEL_FORMAT, MODEL_SCHEMA_VERSION, self.to_json(),
                          overwrite=overwrite)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> LearnedModel:
        """A model from its JSON body; every field is checked, and a bad one is named by its
        path (``rules[0].precondition[2].positive: expected a boolean ...``)."""
        return cls._from_document(data, "rules")

    @classmethod
    def _from_document(cls, data: Any, rules_key: str) -> LearnedModel:
        body = as_object(data, "model")
        signature = signature_from_json(required(body, "signature", ""), "signature")
        entries = as_list(required(body, rules_key, ""), rules_key)
        rules = tuple(rule_from_json(r, signature, sub(rules_key, i))
                      for i, r in enumerate(entries))
        first: dict[str, int] = {}
        for i, rule in enumerate(rules):
            if rule.name in first:
                raise FileFormatError(
                    f"{sub(sub(rules_key, i), 'name')}: duplicate rule name {rule.name!r} "
                    f"(also {sub(rules_key, first[rule.name])}); each rule is one PDDL action"
                )
            first[rule.name] = i
        metadata = as_metadata(body.get("metadata", {}), "metadata")
        return cls(signature=signature, rules=rules, metadata=metadata)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LearnedModel:
        document = read_json(path, MODEL_FORMAT, MODEL_SCHEMA_VERSION, older=_OLDER_SCHEMAS)
        # version 1 called the rules "operators"; errors name the key the file has
        key = "operators" if document["schema_version"] == 1 and "operators" in document else (
            "rules"
        )
        try:
            return cls._from_document(document, key)
        except FileFormatError as error:
            raise FileFormatError(f"{path}: {error}") from None
