"""Backward-monotone formulas: literals, ``&``, ``|`` and ``F``, and their term form.

Every formula of this fragment, true at a position, is true at every earlier one. So
``F(p & φ1 & φ2)`` (``p`` propositional, the ``φi`` in the fragment) holds iff ``φ1`` and
``φ2`` hold at the *earliest* position where ``p`` does: a later witness's ``φi`` holds
earlier too. A formula is then a disjunction of *terms*, each a propositional guard and
the formulas that must hold from the guard's earliest position; ``compile.witness``
gives each term one fluent. Only a ``|`` that mixes propositional and temporal operands is
distributed over the ``&`` above it; the rest is kept whole, so the term form is linear in
the formula except for such mixes (``(a | F x) & (b | F y) & …``), which the bounds
refuse.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl import formula as ltl

MAX_TERMS_PER_NODE = 4
"""Terms per node of the formula the whole may expand into before a compiler should take
another route: ``(a | F x) & (b | F y) & …`` has 2ⁿ terms."""
MAX_GUARD_TERMS = 16
"""Conjunctions of literals a propositional guard may expand into (one action each)."""


@dataclass(frozen=True)
class Term:
    """``guard`` (propositional) holds at some position of the context, and from the
    earliest such position the ``then`` formulas (backward monotone) hold."""

    guard: ltl.Formula
    then: tuple[ltl.Formula, ...]


def _propositional(f: ltl.Formula) -> bool:
    return all(isinstance(g, ltl.Prop | ltl.Not | ltl.And | ltl.Or | ltl.Constant)
               for g in f.subformulas())


def is_unit(f: ltl.Formula) -> bool:
    """A positive combination of eventualities: a unit a term's ``then`` holds whole."""
    if isinstance(f, ltl.Eventually):
        return True
    return isinstance(f, ltl.And | ltl.Or) and all(is_unit(g) for g in f.operands)


def in_fragment(f: ltl.Formula) -> bool:
    """Whether the NNF ``f`` uses only literals, ``&``, ``|`` and ``F``."""
    return all(isinstance(g, ltl.Prop | ltl.Not | ltl.And | ltl.Or | ltl.Constant
                          | ltl.Eventually)
               and (not isinstance(g, ltl.Not) or isinstance(g.operand, ltl.Prop))
               for g in f.subformulas())


def terms(f: ltl.Formula) -> list[Term]:
    """``f`` (in the fragment) as a disjunction of terms: propositional parts and units
    are kept whole, only a ``|`` mixing the two is distributed."""
    if _propositional(f):
        return [] if f == ltl.FALSE else [Term(f, ())]
    if is_unit(f):
        return [Term(ltl.TRUE, (f,))]
    if isinstance(f, ltl.Or):
        return [t for g in f.operands for t in terms(g)]
    assert isinstance(f, ltl.And), f
    out = [Term(ltl.TRUE, ())]
    for g in f.operands:
        out = [Term(_and(a.guard, b.guard), a.then + b.then)
               for a in out for b in terms(g)]
    return out


def _and(a: ltl.Formula, b: ltl.Formula) -> ltl.Formula:
    if a == ltl.TRUE:
        return b
    return a if b == ltl.TRUE else ltl.conj(a, b)


def guard_conjunctions(guard: ltl.Formula) -> list[list[tuple[Atom, bool]]] | None:
    """The guard's DNF as lists of literals (``[]`` when it cannot hold), or None past
    ``MAX_GUARD_TERMS``."""
    if isinstance(guard, ltl.Constant):
        return [[]] if guard.value else []
    if isinstance(guard, ltl.Prop):
        return [[(guard.atom, True)]]
    if isinstance(guard, ltl.Not):
        assert isinstance(guard.operand, ltl.Prop)
        return [[(guard.operand.atom, False)]]
    found = [guard_conjunctions(g) for g in guard.children]
    parts = [p for p in found if p is not None]
    if len(parts) < len(found):
        return None
    if isinstance(guard, ltl.Or):
        out = [c for p in parts for c in p]
    else:
        out = [list(itertools.chain(*combo)) for combo in itertools.product(*parts)]
    out = [c for c in out if not any((a, not s) in c for a, s in c)]  # p & !p: never
    return out if len(out) <= MAX_GUARD_TERMS else None


def eventualities(f: ltl.Formula) -> list[ltl.Eventually]:
    """The outermost ``F`` nodes of a unit."""
    if isinstance(f, ltl.Eventually):
        return [f]
    return [e for g in f.children for e in eventualities(g)]




def expands_within(formula: ltl.Formula, budget: int) -> bool:
    """Whether the term forms of ``formula`` and of every eventuality inside, taken as
    the witness encoding takes them, come to at most ``budget`` terms, each guard within
    ``MAX_GUARD_TERMS``."""
    count = 0

    def walk(found: list[Term]) -> bool:
        nonlocal count
        for term in found:
            count += 1
            if count > budget or guard_conjunctions(term.guard) is None:
                return False
            for unit in term.then:
                if not all(walk(terms(e.operand)) for e in eventualities(unit)):
                    return False
        return True

    return walk(terms(formula))


def witness_budget(formula: ltl.Formula) -> int:
    """The terms the witness encoding allows ``formula``: linear in its size."""
    return MAX_TERMS_PER_NODE * sum(1 for _ in formula.subformulas()) + 16


__all__ = ["MAX_GUARD_TERMS", "MAX_TERMS_PER_NODE", "Term", "eventualities",
           "expands_within", "guard_conjunctions", "in_fragment", "is_unit", "terms",
           "witness_budget"]
