"""Warn when an instruction seems to order atoms that, in the model, never become false.

In Room no rule deletes ``Visited(X)``, so once a room is visited it stays visited. The
formula ``F(Visited(r3) & F Visited(r2))`` reads as "r3, then r2", but a plan that visits
r2 first and r3 later satisfies it: when r3 is reached, ``Visited(r2)`` is still true, so
``F Visited(r2)`` holds there. The formula and the plan are both right; the user meant an
order the formula does not state. Users trip over this, so ``solve`` and ``run`` warn.

Which shapes "order" atoms. An *eventuality* is ``F phi`` or ``psi U phi`` (in positive
polarity: not under ``!``, the left of ``->``, ``<->``); ``phi`` is its *target*. The atoms
the target requires *now* are those it contains through ``&`` and ``|`` only (for
``(a | b) & F c`` these are ``a`` and ``b``). The atoms it requires *later* are the now-atoms
of the targets of eventualities it contains through ``&``, ``|``, ``X`` and ``WX`` (for
``a & X F c`` that is ``c``; deeper links of a chain ``F(a & F(b & F c))`` are pairs of their
own). The eventuality seems to order ``(a, c)`` for every now-atom ``a`` and later atom
``c``.

When the order is lost. ``F(a & F c)`` is the same as ``F a & F c`` exactly when ``c`` never
becomes false once true: if ``c`` came first it still holds when ``a`` comes. Whether ``a`` is
monotone does not matter (``F(Visited(r3) & F At(r2))``, "at r2 after having visited r3",
does order). So a pair is reported when its *later* atom's predicate is monotone
(:meth:`~ltl2pddl.core.model.LearnedModel.monotone_predicates`: no rule's effect deletes it), unless
the formula states the order another way, by a guard ``!c U (... a ...)`` ("no ``c``
before ``a``").

Monotonicity is judged per predicate, as the model's rules are lifted: a rule deleting
``Visited(X)`` for some ``X`` makes every ``Visited`` atom non-monotone.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl import formula as ltl
from ltl2pddl.ltl.formula import Formula


@dataclass(frozen=True)
class UnorderedPair:
    """``within`` seems to put ``earlier`` before ``later``, but ``later`` is monotone."""

    earlier: Atom
    later: Atom
    within: Formula
    """The eventuality that seems to order them."""


def _reached(f: Formula, through_next: bool) -> list[Formula]:
    """The first nodes below ``f`` (itself included) that are not ``&``/``|`` (nor ``X``/``WX``
    when ``through_next``), left to right."""
    out: list[Formula] = []
    stack = [f]
    while stack:
        g = stack.pop()
        if isinstance(g, ltl.And | ltl.Or):
            stack.extend(reversed(g.operands))
        elif through_next and isinstance(g, ltl.Next | ltl.WeakNext):
            stack.append(g.operand)
        else:
            out.append(g)
    return out


def _now_atoms(f: Formula) -> list[Atom]:
    """Atoms ``f`` requires at the position it is evaluated, through ``&``/``|`` only."""
    return [g.atom for g in _reached(f, through_next=False) if isinstance(g, ltl.Prop)]


def _target(f: Formula) -> Formula | None:
    if isinstance(f, ltl.Eventually):
        return f.operand
    if isinstance(f, ltl.Until):
        return f.right
    return None


def _later_atoms(target: Formula) -> list[Atom]:
    """Now-atoms of the eventualities ``target`` contains through ``& | X WX``."""
    targets = [_target(g) for g in _reached(target, through_next=True)]
    return [atom for inner in targets if inner is not None for atom in _now_atoms(inner)]


def _positive_nodes(formula: Formula) -> list[Formula]:
    """Subformulas in positive polarity, parents first (iterative: depth does not matter)."""
    out: list[Formula] = []
    stack = [formula]
    while stack:
        g = stack.pop()
        out.append(g)
        if isinstance(g, ltl.Not | ltl.Equiv):
            continue
        children = (g.right,) if isinstance(g, ltl.Implies) else g.children
        stack.extend(reversed(children))
    return out


def _guards(formula: Formula) -> set[tuple[Atom, Atom]]:
    """``(a, c)`` for each ``!c U phi`` (or ``!c & ... U phi``) with ``a`` now in ``phi``:
    such a guard states that ``c`` does not come before ``a``."""
    out: set[tuple[Atom, Atom]] = set()
    for g in _positive_nodes(formula):
        if not isinstance(g, ltl.Until):
            continue
        left = g.left.operands if isinstance(g.left, ltl.And) else (g.left,)
        banned = [x.operand.atom for x in left
                  if isinstance(x, ltl.Not) and isinstance(x.operand, ltl.Prop)]
        out.update((a, c) for a in _now_atoms(g.right) for c in banned)
    return out


def unordered_pairs(formula: Formula, model: LearnedModel) -> tuple[UnorderedPair, ...]:
    """Every pair of atoms the formula seems to order but does not (see the module doc)."""
    monotone = model.monotone_predicates()
    guarded = _guards(formula)
    found: dict[tuple[Atom, Atom], UnorderedPair] = {}
    for node in _positive_nodes(formula):
        target = _target(node)
        if target is None:
            continue
        for later in _later_atoms(target):
            if later.predicate not in monotone:
                continue
            for earlier in _now_atoms(target):
                key = (earlier, later)
                if earlier != later and key not in guarded and key not in found:
                    found[key] = UnorderedPair(earlier, later, node)
    return tuple(found.values())


def _counterparts(atom: Atom, model: LearnedModel, monotone: frozenset[str]) -> list[Atom]:
    """Non-monotone atoms over the same objects: ``Visited(r2)`` -> ``At(r2)``."""
    sig = model.signature
    if atom.predicate not in monotone or not sig.has_predicate(atom.predicate):
        return [atom]
    types = sig.predicate(atom.predicate).types
    return [Atom(p.name, atom.args) for p in sig.predicates
            if p.types == types and p.name not in monotone]


def _join(items: Iterable[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} and {items[-1]}"


def monotone_order_warnings(formula: Formula, model: LearnedModel) -> list[str]:
    """One message per outermost seemingly-ordering eventuality; empty when nothing is lost.

    For API users; ``solve`` and ``run`` print these to stderr once, prefixed ``warning:``.
    """
    pairs = unordered_pairs(formula, model)
    if not pairs:
        return []
    monotone = model.monotone_predicates()
    # group the pairs under the outermost eventuality whose subtree holds them; by node
    # identity, as hashing or comparing a deep formula would recurse through it
    roots: list[Formula] = []
    groups: dict[int, list[UnorderedPair]] = {}
    for pair in pairs:
        root = next((r for r in roots if _contains(r, pair.within)), None)
        if root is None:
            root = pair.within
            roots.append(root)
        groups.setdefault(id(root), []).append(pair)
    messages = []
    for root in roots:
        atoms: list[Atom] = []
        for pair in groups[id(root)]:
            for atom in (pair.earlier, pair.later):
                if atom not in atoms:
                    atoms.append(atom)
        stuck = [a for a in atoms if a.predicate in monotone]
        predicates = sorted({a.predicate for a in stuck})
        verb = "never becomes" if len(stuck) == 1 else "never become"
        message = (f"{_join(str(a) for a in stuck)} {verb} false once true (no rule deletes "
                   f"{_join(predicates)}), so {root} does not order them")
        options = [_counterparts(a, model, monotone) for a in atoms]
        if all(options):
            alternatives = [", ".join(str(opts[i]) for opts in options)
                            for i in range(min(len(o) for o in options))]
            message += f"; to order them use {' or '.join(alternatives)}"
        messages.append(message)
    return messages


def _contains(root: Formula, node: Formula) -> bool:
    stack = [root]
    while stack:
        g = stack.pop()
        if g is node:
            return True
        stack.extend(g.children)
    return False


__all__ = ["UnorderedPair", "monotone_order_warnings", "unordered_pairs"]
