"""Ordered visits need no Spot: the automaton of ``F(a1 & F(a2 & ... F an))`` is a chain.

Spot's translation grows with the number of distinct atoms (16 ordered visits took
1.9 s, 32 did not finish in a minute), although the minimal automaton of a sequence has
one state per subgoal done. Built directly: state ``k`` means the first ``k`` subgoals are
done, and a label advances it past every next subgoal it holds at once (``F`` includes
the present, so ``a2`` holding where ``a1`` is reached counts). Doing a subgoal as soon as
it holds never hurts, so this deterministic automaton accepts exactly the traces that
satisfy the formula, under co-safe and LTLf semantics alike (the formula is co-safe by its
syntax, and its good prefixes are the finite traces that satisfy it).
"""

from __future__ import annotations

from collections import deque

from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl.automaton import Automaton, Edge, Guard
from ltl2pddl.ltl.formula import And, Eventually, Formula, Prop, Semantics


def sequence_atoms(formula: Formula) -> tuple[Atom, ...] | None:
    """``(a1, .., an)`` of ``F(a1 & F(a2 & ... F an))`` (atoms, n >= 1), else None."""
    atoms: list[Atom] = []
    node = formula
    while True:
        if not isinstance(node, Eventually):
            return None
        inner = node.operand
        if isinstance(inner, Prop):
            atoms.append(inner.atom)
            return tuple(atoms)
        if not (isinstance(inner, And) and len(inner.operands) == 2):
            return None
        first, rest = inner.operands
        if not isinstance(first, Prop):
            first, rest = rest, first
        if not isinstance(first, Prop):
            return None
        atoms.append(first.atom)
        node = rest


def chain_automaton(formula: Formula, semantics: Semantics) -> Automaton | None:
    """The minimal automaton of an ordered-visits formula, without Spot; None for any
    other shape."""
    atoms = sequence_atoms(formula)
    if atoms is None:
        return None
    n = len(atoms)
    edges: list[tuple[int, Guard, int]] = []
    for k in range(n):
        for j in range(k, n + 1):  # a label holding a(k+1) .. a(j) and not a(j+1)
            literals = {a: True for a in atoms[k:j]}
            if j < n:
                if literals.get(atoms[j]) is True:
                    continue  # a(j+1) is one of the atoms that hold: it advances further
                literals[atoms[j]] = False
            term = tuple(sorted(literals.items(), key=lambda lit: (str(lit[0]), lit[1])))
            edges.append((k, (term,), j))
    edges.append((n, ((),), n))
    reachable = _reachable(edges)
    number = {q: i for i, q in enumerate(sorted(reachable))}
    kept: tuple[Edge, ...] = tuple((number[s], g, number[d]) for s, g, d in edges
                                   if s in reachable)
    return Automaton(states=tuple(range(len(number))), initial=0,
                     accepting=frozenset({number[n]}), edges=kept, semantics=semantics,
                     formula=str(formula))


def _reachable(edges: list[tuple[int, Guard, int]]) -> set[int]:
    out: dict[int, list[int]] = {}
    for s, _, d in edges:
        out.setdefault(s, []).append(d)
    seen, frontier = {0}, deque([0])
    while frontier:
        for d in out.get(frontier.popleft(), []):
            if d not in seen:
                seen.add(d)
                frontier.append(d)
    return seen
