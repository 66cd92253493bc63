"""LTLf on one finite trace, evaluated directly: the independent check of plans.

A plan is checked against an instruction (or against a problem's trajectory constraints,
see ``ltl2pddl.compile.constraints``) by simulating it and asking whether the trace of its
states satisfies the formula. The compilation under test goes through Spot's automata, so
this check must not: it reads the formula's own semantics off the syntax tree, so that a
wrong automaton, a wrong product or a wrong PDDL3 compilation cannot agree with itself.

Semantics (standard LTLf, De Giacomo & Vardi 2013). A trace is a non-empty sequence of labels
``L(s0) ... L(sn)``, position 0 being the initial state's, a label being the set of atoms true
in that state (closed world: an atom not in it is false). At position ``i``:

* ``X f`` (strong next): ``i < n`` and ``f`` at ``i+1``; false at the last position;
* ``WX f`` (weak next): ``i = n`` or ``f`` at ``i+1``; so ``WX false`` holds exactly at the last
  position, which is how "the trace ends here" is written;
* ``F f``: ``f`` at some ``j`` in ``i..n``; ``G f``: at every such ``j``;
* ``a U b``: ``b`` at some ``j >= i`` and ``a`` at ``i..j-1``; ``a W b``: ``a U b`` or ``G a``;
* ``a R b``: ``!(!a U !b)``, i.e. ``b`` up to and including the first ``a``, or ``b`` to the end;
* ``a M b``: ``b U (a & b)``.

The evaluation fills one truth vector over the positions per distinct node, children before
parents, and sweeps the temporal operators backwards from the last position: time and space
``O(|formula| x |trace|)``, and no recursion, so any depth of formula is fine. Nodes are keyed
by identity, not by value: hashing a frozen dataclass walks its whole subtree, recursively.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import ArgumentTypeError, InputError, expect_type
from ltl2pddl.ltl.formula import (
    Always,
    And,
    Constant,
    Equiv,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Release,
    StrongRelease,
    Until,
    WeakNext,
    WeakUntil,
)

__all__ = ["failing_conjuncts", "holds_on_trace", "truth_along"]

Label = Collection[Atom]


def _check_trace(labels: Sequence[Label], where: str) -> None:
    """A trace is a non-empty sequence of collections of atoms; a str or a set is no trace
    (a set has no order), and a label that is an atom itself is a common slip."""
    if isinstance(labels, str | bytes) or not isinstance(labels, Sequence):
        raise ArgumentTypeError(f"{where}: labels must be a sequence (list or tuple) of sets "
                                f"of atoms, got {type(labels).__name__}")
    if not labels:
        raise InputError(f"{where}: a trace has at least one state; pass the label of the "
                         "initial state first")
    for i, label in enumerate(labels):
        if isinstance(label, Atom | str) or not isinstance(label, Collection):
            raise ArgumentTypeError(f"{where}: labels[{i}] must be a set of atoms, got "
                                    f"{type(label).__name__}")


def _postorder(formula: Formula, where: str) -> list[Formula]:
    """The distinct nodes (by identity), every node after all of its children; iterative."""
    order: list[Formula] = []
    seen: set[int] = set()
    stack: list[tuple[Formula, bool]] = [(formula, False)]
    while stack:
        node, expanded = stack.pop()
        if expanded:
            order.append(node)
            continue
        if id(node) in seen:
            continue
        if not isinstance(node, Formula):
            raise ArgumentTypeError(f"{where}: every node must be a Formula, got "
                                    f"{type(node).__name__}")
        seen.add(id(node))
        stack.append((node, True))
        stack.extend((c, False) for c in node.children if id(c) not in seen)
    return order


def _vector(node: Formula, labels: Sequence[Label], values: dict[int, list[bool]],
            where: str) -> list[bool]:
    """The truth of ``node`` at every position, its children's vectors being in ``values``."""
    n = len(labels)
    if isinstance(node, Constant):
        return [bool(node.value)] * n
    if isinstance(node, Prop):
        return [node.atom in label for label in labels]
    kids = [values[id(c)] for c in node.children]
    if isinstance(node, Not):
        return [not v for v in kids[0]]
    if isinstance(node, And):
        return [all(column) for column in zip(*kids, strict=True)]
    if isinstance(node, Or):
        return [any(column) for column in zip(*kids, strict=True)]
    if isinstance(node, Implies):
        return [not a or b for a, b in zip(kids[0], kids[1], strict=True)]
    if isinstance(node, Equiv):
        return [a == b for a, b in zip(kids[0], kids[1], strict=True)]
    if isinstance(node, Next | WeakNext):
        return kids[0][1:] + [isinstance(node, WeakNext)]
    out = [False] * n
    last = n - 1
    if isinstance(node, Eventually | Always):
        (f,) = kids
        out[last] = f[last]
        for i in range(last - 1, -1, -1):
            out[i] = (f[i] or out[i + 1]) if isinstance(node, Eventually) else (
                f[i] and out[i + 1])
        return out
    if isinstance(node, Until | WeakUntil | Release | StrongRelease):
        a, b = kids
        if isinstance(node, Until):
            out[last] = b[last]
        elif isinstance(node, WeakUntil):
            out[last] = b[last] or a[last]
        elif isinstance(node, Release):
            out[last] = b[last]
        else:
            out[last] = a[last] and b[last]
        until = isinstance(node, Until | WeakUntil)
        for i in range(last - 1, -1, -1):
            out[i] = (b[i] or (a[i] and out[i + 1])) if until else (
                b[i] and (a[i] or out[i + 1]))
        return out
    raise ArgumentTypeError(f"{where}: not a formula node: {type(node).__name__}")


def truth_along(formula: Formula, labels: Sequence[Label]) -> list[bool]:
    """The truth of ``formula`` at each position of the trace (``[0]`` is the answer of
    :func:`holds_on_trace`); for messages that say where an instruction fails."""
    expect_type(formula, Formula, "truth_along: formula", "a Formula")
    _check_trace(labels, "truth_along")
    values: dict[int, list[bool]] = {}
    for node in _postorder(formula, "truth_along: formula"):
        values[id(node)] = _vector(node, labels, values, "truth_along: formula")
    return values[id(formula)]


def holds_on_trace(formula: Formula, labels: Sequence[Label]) -> bool:
    """Does the finite trace whose states have these labels, in order, satisfy ``formula``
    under LTLf? ``labels[0]`` is the initial state's label (see the module docstring)."""
    expect_type(formula, Formula, "holds_on_trace: formula", "a Formula")
    _check_trace(labels, "holds_on_trace")
    return truth_along(formula, labels)[0]


def failing_conjuncts(formula: Formula, labels: Sequence[Label]) -> list[Formula]:
    """The top-level conjuncts of ``formula`` that the trace violates (nested ``&`` are
    flattened), in order; empty when it satisfies them all. A conjunction of trajectory
    constraints is checked this way so that a message can name the constraint broken."""
    expect_type(formula, Formula, "failing_conjuncts: formula", "a Formula")
    _check_trace(labels, "failing_conjuncts")
    parts: list[Formula] = []
    stack = [formula]
    while stack:
        node = stack.pop()
        if isinstance(node, And):
            stack.extend(reversed(node.operands))
        else:
            parts.append(node)
    return [part for part in parts if not truth_along(part, labels)[0]]
