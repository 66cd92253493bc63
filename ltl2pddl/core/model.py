"""The learned model Φ: rules that give the distribution of successors of (s, a)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from ltl2pddl.core.rules import Rule, StateIndex, successor_distribution
from ltl2pddl.core.symbols import GroundAction, Signature, State, Transition, Universe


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
