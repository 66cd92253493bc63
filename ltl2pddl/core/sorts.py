"""Kept literals a problem's sorts make redundant: the untyped IPC domains' way of typing.

Domains written without ``:typing`` (IPC depot, gripper, logistics) type their objects
with static unary predicates: ``truck(x)``, ``place(y)``. The safe learner keeps every
literal that held at every success (``learners.completion``), so depot's ``drive`` keeps
``¬at(x,x)``, ``¬on(y,z)``, ``¬lifting(z,y)``, ``¬hoist(x)``: 68 literals beside the 4 of
the true action, 497 over the domain. Each is true wherever the rule applies, because a
truck is never a place, and nothing but a locatable is ever ``at`` a place. But a planner
cannot know that: Fast Downward compiles a negative condition on a fluent it cannot rule
out into one operator per other value of its variable, and on depot it solved 4 problems
of 6 in 60 s on the safe domain against 5 on the same domain without them.

A *sort* is a static unary predicate (no rule adds or deletes it); an object's *profile*
is the set of sorts it has in the start state, fixed in every reachable state. The
invariant proven here says which profiles each argument of each predicate can hold:
``allowed[(at, 1)]`` = the profiles of the objects ever ``at`` something. It holds at the
start (it is read from there), and it is closed under every rule's adds: an added
``at(x, z)`` puts at position 1 only a profile ``x`` can have where the rule applies
(its sort literals, and the allowed profiles of the other atoms it requires ``x`` in).
By induction it holds in every reachable state. A kept literal is then redundant where
the rest of its rule leaves its variables no profile it could be false with:
``¬at(x,x)`` when no truck's profile is allowed at ``at``'s second place, ``place(y)``
when every profile ``at(x,y)`` allows for ``y`` holds ``place``.

The invariant must also hold for the pruned model, whose rules require less, so the
closure is recomputed on it and the pruning redone from the bigger sets until they no
longer grow. Then the pruned model, from this start, reaches the same states and applies
the same actions as the whole one: a plan on one is a plan on the other. Literals over a
rule's effect variables stay (bindings are tried in an order the literals set), and so do
quantified ones.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.pruning import prune_rule, with_rules
from ltl2pddl.core.rules import Literal, Rule
from ltl2pddl.core.symbols import State

Profile = frozenset[str]
Allowed = dict[tuple[str, int], frozenset[Profile]]


@dataclass(frozen=True)
class Sorts:
    """A start state's sorts: the sort predicates, every object's profile (the empty one
    stands for objects the start names nowhere), and the argument invariant."""

    sorts: frozenset[str]
    profiles: frozenset[Profile]
    allowed: Mapping[tuple[str, int], frozenset[Profile]]

    def candidates(self, variable: str, literals: Iterable[Literal]) -> set[Profile]:
        """The profiles ``variable`` can have where ``literals`` hold in a reachable state."""
        left = set(self.profiles)
        for lit in literals:
            if lit.exists or variable not in lit.atom.args:
                continue
            predicate = lit.atom.predicate
            if predicate in self.sorts:
                left = {p for p in left if (predicate in p) == lit.positive}
            elif lit.positive:
                for i, arg in enumerate(lit.atom.args):
                    if arg == variable:
                        left &= self.allowed.get((predicate, i), frozenset())
        return left


def static_predicates(model: LearnedModel) -> frozenset[str]:
    """The predicates no outcome of any rule adds or deletes."""
    changed = {atom.predicate for rule in model.rules for outcome in rule.outcomes
               for atom in outcome.effect.add | outcome.effect.delete}
    return frozenset(p.name for p in model.signature.predicates if p.name not in changed)


def sorts_from(model: LearnedModel, start: State) -> Sorts:
    """The sorts of ``start`` and the invariant closed under ``model``'s rules."""
    static = static_predicates(model)
    sorts = frozenset(p.name for p in model.signature.predicates
                      if p.name in static and len(p.types) == 1)
    profile: dict[str, set[str]] = {}
    for atom in start:
        for obj in atom.args:
            profile.setdefault(obj, set())
        if atom.predicate in sorts:
            profile[atom.args[0]].add(atom.predicate)
    profiles = frozenset({frozenset(p) for p in profile.values()} | {frozenset()})
    allowed: Allowed = {}
    for atom in start:
        if atom.predicate not in sorts:
            for i, obj in enumerate(atom.args):
                key = (atom.predicate, i)
                allowed[key] = allowed.get(key, frozenset()) | {frozenset(profile[obj])}
    return _closed(Sorts(sorts, profiles, allowed), model.rules)


def _closed(sorts: Sorts, rules: Sequence[Rule]) -> Sorts:
    """``sorts`` with its allowed sets grown until every rule's adds keep them."""
    allowed: Allowed = dict(sorts.allowed)
    grown = True
    while grown:
        grown = False
        current = dataclasses.replace(sorts, allowed=dict(allowed))
        for rule in rules:
            for outcome in rule.outcomes:
                if outcome.probability <= 0:
                    continue
                for atom in outcome.effect.add:
                    for i, arg in enumerate(atom.args):
                        key = (atom.predicate, i)
                        have = allowed.get(key, frozenset())
                        new = current.candidates(arg, rule.precondition) - have
                        if new:
                            allowed[key] = have | new
                            grown = True
    return dataclasses.replace(sorts, allowed=allowed)


def _redundant(lit: Literal, rest: Sequence[Literal], sorts: Sorts) -> bool:
    """Whether ``rest`` and the invariant imply ``lit``."""
    predicate, args = lit.atom.predicate, lit.atom.args
    if predicate in sorts.sorts:
        holds_for = [predicate in p for p in sorts.candidates(args[0], rest)]
        return all(h == lit.positive for h in holds_for)
    if lit.positive:
        return False
    for variable in set(args):
        shared = set(sorts.candidates(variable, rest))
        for i, arg in enumerate(args):
            if arg == variable:
                shared &= sorts.allowed.get((predicate, i), frozenset())
        if not shared:  # no object it may bind can stand there: the atom is false
            return True
    return False


def _redundant_under(sorts: Sorts, lit: Literal, rest: Sequence[Literal]) -> bool:
    return _redundant(lit, rest, sorts)


def without_sort_implied(model: LearnedModel, start: State) -> LearnedModel:
    """``model`` without the kept literals the sorts of ``start`` imply; the model itself
    when there are none."""
    sorts = sorts_from(model, start)
    if not sorts.sorts:
        return model
    while True:
        # negative literals first: a sort literal such as truck(x) is what rules out most
        # of them (¬hoist(x), ¬at(x,x)), and once dropped would prove nothing
        redundant = functools.partial(_redundant_under, sorts)
        rules = tuple(prune_rule(rule, redundant, negatives_first=True)
                      for rule in model.rules)
        closed = _closed(sorts, rules)
        if closed.allowed == sorts.allowed:
            break
        sorts = closed  # the pruned rules add more: redo from the whole model
    return with_rules(model, rules)


__all__ = ["Sorts", "sorts_from", "static_predicates", "without_sort_implied"]
