"""Conditions a learned model's own invariants make redundant, for one start state.

The safe learner keeps every literal that held at every success (``learners.completion``),
so Room's moves keep ``Visited(X)`` beside ``At(X)``. Planning on such a model is correct
but can be much slower: ``Visited`` is then read by a precondition, and value iteration can
no longer leave it out of its states (the Room tasks of ``examples/vi_grounding.py``:
22,553 product states against 251). Yet ``At(X) → Visited(X)`` holds in every state
reachable from a start where it holds, because every rule that makes ``At(Y)`` true makes
``Visited(Y)`` true and no rule makes ``Visited`` false: a rule that requires ``At(X)``
requires ``Visited(X)`` for nothing.

``without_implied`` drops such kept literals, proving each one with an invariant
``P(x̄) → L(x̄')`` between a literal ``P`` of the same precondition and the kept literal
``L`` (its arguments among ``P``'s), by induction: it holds at the start, and every
outcome of every rule preserves it, read syntactically and conservatively (an outcome
that might falsify it under some binding refutes it). Reachable states, applicable
actions, values and plans are those of the whole model: nothing is dropped that any
reachable state could need. Only literals kept for safety are candidates; what the data
required stays as learned.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.mutexes import without_mutex_implied
from ltl2pddl.core.pruning import with_rules
from ltl2pddl.core.rules import LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.sorts import without_sort_implied
from ltl2pddl.core.symbols import Atom, State


@dataclass(frozen=True)
class Implication:
    """``premise(a₁…aₙ) → [¬]conclusion(a_{m₁}…a_{mₖ})`` for all objects: ``positions``
    picks the conclusion's arguments among the premise's."""

    premise: str
    arity: int
    """The premise's."""
    conclusion: str
    positive: bool
    positions: tuple[int, ...]

    def image(self, atom: LiftedAtom) -> LiftedAtom:
        """The conclusion's atom for a premise atom (lifted or ground)."""
        return LiftedAtom(self.conclusion, tuple(atom.args[i] for i in self.positions))


def without_implied(model: LearnedModel, start: State) -> LearnedModel:
    """``model`` without the kept-for-safety literals its invariants imply from ``start``;
    the model itself when there are none. Three kinds of invariant, each proven on what
    the one before leaves: sorts (``core.sorts``: a truck is never a place), mutual
    exclusions (``core.mutexes``: a hoist available lifts nothing), and the implications
    below (Room's ``At(X) → Visited(X)``)."""
    model = without_mutex_implied(without_sort_implied(model, start), start)
    return _without_implications(model, start)


def _without_implications(model: LearnedModel, start: State) -> LearnedModel:
    proven: dict[Implication, bool] = {}
    rules = []
    changed = False
    for rule in model.rules:
        redundant = [lit for lit in rule.kept_for_safety
                     if any(_holds(claim, model.rules, start, proven)
                            for claim in _claims(rule, lit))]
        if redundant:
            changed = True
            rule = dataclasses.replace(
                rule,
                precondition=tuple(x for x in rule.precondition if x not in redundant),
                kept_for_safety=tuple(x for x in rule.kept_for_safety if x not in redundant))
        rules.append(rule)
    return with_rules(model, rules) if changed else model


def _claims(rule: Rule, kept: Literal) -> Iterable[Implication]:
    """The implications that would make ``kept`` redundant in ``rule``: from each positive
    plain literal the data required whose arguments include all of ``kept``'s. Not from
    another kept literal: two kept literals implying each other would both be dropped,
    with nothing left in the rule that implies either."""
    # over the action's own arguments only: a literal over an effect variable is a
    # filter on its bindings, and bindings are tried in an order the literals set
    if kept.exists or not set(kept.atom.args) <= {v for v, _ in rule.parameters[:rule.arity]}:
        return
    for premise in rule.required_precondition:
        if not premise.positive or premise.exists:
            continue
        args = premise.atom.args
        if all(a in args for a in kept.atom.args):
            yield Implication(premise.atom.predicate, len(args), kept.atom.predicate,
                              kept.positive, tuple(args.index(a) for a in kept.atom.args))


def _holds(claim: Implication, rules: Iterable[Rule], start: State,
           proven: dict[Implication, bool]) -> bool:
    if claim not in proven:
        proven[claim] = _at_start(claim, start) and all(
            _preserved(claim, rule, outcome) for rule in rules for outcome in rule.outcomes
            if outcome.probability > 0)
    return proven[claim]


def _at_start(claim: Implication, start: State) -> bool:
    for atom in start:
        if atom.predicate == claim.premise:
            image = claim.image(LiftedAtom(atom.predicate, atom.args))
            if (Atom(image.predicate, image.args) in start) != claim.positive:
                return False
    return True


def _preserved(claim: Implication, rule: Rule, outcome: Outcome) -> bool:
    """Whether ``outcome`` of ``rule`` keeps the claim, from a state where it holds, under
    every binding."""
    add, delete = outcome.effect.add, outcome.effect.delete
    pre = set(rule.precondition)
    positive_pre = {lit.atom for lit in pre if lit.positive and not lit.exists}
    negative_pre = {lit.atom for lit in pre if not lit.positive and not lit.exists}
    conclusion_added = any(a.predicate == claim.conclusion for a in add)
    conclusion_deleted = any(a.predicate == claim.conclusion for a in delete)
    for premise in add:
        if premise.predicate != claim.premise:
            continue
        image = claim.image(premise)
        # the premise becomes (or stays) true: the conclusion must be so after
        if claim.positive:
            made = image in add
            kept = (not conclusion_deleted
                    and (image in positive_pre or premise in positive_pre))
        else:
            made = image in delete and not conclusion_added
            kept = (not conclusion_added
                    and (image in negative_pre or premise in positive_pre))
        if not (made or kept):
            return False
    # the conclusion becomes false somewhere: no premise may be true there after
    falsifiers = delete if claim.positive else add
    for atom in falsifiers:
        if atom.predicate != claim.conclusion:
            continue
        if claim.positive and atom in add:
            continue  # add wins: it stays true
        if not _premise_gone(claim, atom, add, delete, negative_pre):
            return False
    return True


def _premise_gone(claim: Implication, conclusion: LiftedAtom, add: frozenset[LiftedAtom],
                  delete: frozenset[LiftedAtom], negative_pre: set[LiftedAtom]) -> bool:
    """Whether every premise whose image is ``conclusion`` is false after the outcome:
    only decidable when the premise's arguments are all the conclusion's (then it is one
    atom), and it is deleted or required false, and no premise is added."""
    if sorted(claim.positions) != list(range(claim.arity)):
        return False
    if any(a.predicate == claim.premise for a in add):
        return False
    premise = LiftedAtom(claim.premise, tuple(
        conclusion.args[claim.positions.index(i)] for i in range(claim.arity)))
    return premise in delete or premise in negative_pre


__all__ = ["Implication", "without_implied"]
