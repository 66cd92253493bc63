"""Dropping kept-for-safety literals one at a time, the shared step of the invariant
modules (``sorts``, ``mutexes``, ``invariants``).

Each literal is tried against the precondition as it stands after the drops before it:
a drop is justified by what is left, so each is sound on its own and in sequence (what
justified an earlier drop is implied by what remains). Only literals over the action's
own parameters are candidates: a literal over an effect variable filters its bindings,
and bindings are tried in an order the literals set. Quantified literals stay.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Literal, Rule

Redundant = Callable[[Literal, Sequence[Literal]], bool]
"""(kept literal, the rest of the precondition) -> whether the rest implies it."""


def prune_rule(rule: Rule, redundant: Redundant, negatives_first: bool = False) -> Rule:
    """``rule`` without the kept literals ``redundant`` says the rest implies."""
    own = {v for v, _ in rule.parameters[: rule.arity]}
    precondition = list(rule.precondition)
    kept = (sorted(rule.kept_for_safety, key=lambda x: x.positive) if negatives_first
            else list(rule.kept_for_safety))
    for lit in kept:
        if lit.exists or not set(lit.atom.args) <= own:
            continue
        rest = [x for x in precondition if x != lit]
        if redundant(lit, rest):
            precondition = rest
    if len(precondition) == len(rule.precondition):
        return rule
    return dataclasses.replace(
        rule, precondition=tuple(precondition),
        kept_for_safety=tuple(x for x in rule.kept_for_safety if x in precondition))


def with_rules(model: LearnedModel, rules: Sequence[Rule]) -> LearnedModel:
    """``model`` with ``rules`` (the same rules, pruned), tried in the whole model's order:
    rules are tried most specific first, by their number of literals, which pruning
    changes."""
    if tuple(rules) == model.rules:
        return model
    order = tuple(r.name for op in model.signature.operators for r in model.rules_for(op.name))
    return dataclasses.replace(model, rules=tuple(rules), trial_order=order)


__all__ = ["Redundant", "prune_rule", "with_rules"]
