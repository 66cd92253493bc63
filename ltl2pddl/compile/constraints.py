"""A PDDL3 problem's trajectory constraints as one LTLf formula over ground atoms.

UP compiles trajectory constraints away with its ``TrajectoryConstraintsRemover``; we want the
same constraints as an LTLf formula, so that our automaton route can plan for them and so that
any plan (UP's or ours) can be checked against them by ``ltl2pddl.ltl.trace.holds_on_trace``,
independently of both compilations.

Semantics (Gerevini & Long, "Plan constraints and preferences in PDDL3", 2005, section 3): a
plan's state sequence ``s0 .. sn`` includes the initial state, which is exactly the LTLf trace
(position 0 is ``s0``). With ``last`` written ``WX false`` (true only at the last position):

=============================  ==============================  ====================================
PDDL3                          meaning                         LTLf
=============================  ==============================  ====================================
``(always p)``                 p in every state                ``G p``
``(sometime p)``               p in some state                 ``F p``
``(at end p)``                 p in the last state             ``F(p & WX false)``
``(at-most-once p)``           p true during at most one run   ``G(p -> (p W G !p))``
                               of consecutive states
``(sometime-before a b)``      every state with a has a        ``(!a) W (b & !a)``
                               strictly earlier one with b
``(sometime-after a b)``       every state with a has one      ``G(a -> F b)``
                               with b, itself or later
=============================  ==============================  ====================================

``(and ...)`` of constraints is the conjunction; ``forall`` over constraints (and quantifiers in
the conditions) is grounded over the problem's objects of each variable's type, subtypes
included. Atoms are ``Atom(fluent name, (object names...))``, names exactly as UP reports them.

How UP 1.3 reads ``(:constraints ...)`` (``io/pddl_reader.py``), and what we do about it:

* ``always``, ``sometime``, ``at-most-once``, ``sometime-before``, ``sometime-after`` become
  ``Always``, ``Sometime``, ``AtMostOnce``, ``SometimeBefore(a, b)``, ``SometimeAfter(a, b)``
  nodes, arguments in the order written. Several constraints in the block become several
  entries of ``problem.trajectory_constraints``; ``(and c1 c2)`` one ``And`` entry; ``(forall
  (?x - t) c)`` one ``Forall`` entry. Each entry is simplified on the way in, so nested ``and``
  are flattened and a constraint whose condition is constant folds into a bare ``true`` or
  ``false`` (``(always (= b1 b2))`` is the entry ``false``, and so is the whole ``and`` holding
  it).
* ``at end`` has no UP node and the reader fails on it; ``forall`` over an ``and`` of
  constraints, ``forall`` inside ``forall`` and ``forall`` inside ``and`` fail an assertion of
  ``Problem.add_trajectory_constraint``. :func:`readable_by_up` rewrites these exactly before UP
  reads the text: ``(at end p)`` becomes ``(sometime-after (and) p)`` (``G(true -> F p)``, which
  over a finite trace is "p in the last state"; UP's remover then tracks ``p`` with a monitor
  atom and requires it at the end, which is exact), ``and``/``forall`` nests are flattened into
  one constraint per entry, quantifiers merged. ``SometimeAfter(true, p)`` reads back as
  ``at end`` here.
* ``within``, ``always-within``, ``hold-during``, ``hold-after`` (timed constraints) and
  ``preference`` (soft constraints) are refused by UP's reader with a bare ``SyntaxError``;
  :func:`readable_by_up` refuses them first with :class:`UnsupportedConstraint` naming them.
* UP's reader accepts modal operators nested inside one another (``(always (sometime p))``),
  which PDDL3 forbids and UP's remover cannot compile; :func:`constraints_formula` refuses them.

Differences between UP 1.3's ``TrajectoryConstraintsRemover`` and the PDDL3 definitions (we
follow PDDL3):

* A constraint that simplified to the constant ``false`` is silently dropped by the remover (it
  gets a monitor atom that no goal or precondition mentions), so UP finds plans for a problem
  that PDDL3 calls unsolvable, e.g. one with ``(always (= b1 b2))``. Here it is ``false``.
* ``always p`` with p false initially, and ``sometime-before a b`` with a true initially, make
  the remover raise ``UPProblemDefinitionError`` ("PROBLEM NOT SOLVABLE") instead of returning a
  problem without plans; the meaning agrees, the outcome is an exception.
* Otherwise the remover's compilation (Percassi & Gerevini 2019) agrees with the table above,
  by reading its code and on plans: every plan UP's route finds for the problems of
  ``tests/pddl_constraints.py`` satisfies the formula on its simulated trace (its "no plan"
  answers are not checked independently there). Its monitors are updated by regressing the
  conditions through each action, so ``sometime-before`` is strict ("earlier" is a state
  before, as in PDDL3) and ``sometime-after`` counts the state itself.
* Not semantics but reach: the remover grounds the problem first with UP's ``Grounder``, which
  fails (``ValueError`` in ``_purge_items_list``) when an action parameter occurs in two static
  preconditions (the tests' lift domain); and its output has conditional effects (for
  ``sometime-after``, and conditions an action changes only in part), which optimal Fast
  Downward (A* with LM-cut) refuses, so UP's ``ConditionalEffectsRemover`` must run between.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from typing import Any

from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import InputError
from ltl2pddl.io.pddl3_text import UnsupportedConstraint, readable_by_up
from ltl2pddl.ltl.formula import (
    FALSE,
    MAX_FORMULA_DEPTH,
    TRUE,
    Always,
    Constant,
    Equiv,
    Eventually,
    Formula,
    Implies,
    Not,
    Prop,
    WeakNext,
    WeakUntil,
    conj,
    disj,
)

__all__ = [
    "LAST",
    "UnsupportedConstraint",
    "always",
    "at_end",
    "at_most_once",
    "constraint_texts",
    "constraints_formula",
    "pddl_text",
    "readable_by_up",
    "sometime",
    "sometime_after",
    "sometime_before",
]

#: ``WX false``: true exactly at the last position of a finite trace.
LAST: Formula = WeakNext(FALSE)


# --------------------------------------------------------------------------------------------
# The PDDL3 meanings, over formulas


def always(p: Formula) -> Formula:
    return Always(p)


def sometime(p: Formula) -> Formula:
    return Eventually(p)


def at_end(p: Formula) -> Formula:
    return Eventually(conj(p, LAST))


def at_most_once(p: Formula) -> Formula:
    return Always(Implies(p, WeakUntil(p, Always(Not(p)))))


def sometime_before(a: Formula, b: Formula) -> Formula:
    """``a`` only once ``b`` was true strictly earlier: no ``a`` until a ``b`` without ``a``."""
    return WeakUntil(Not(a), conj(b, Not(a)))


def sometime_after(a: Formula, b: Formula) -> Formula:
    return Always(Implies(a, Eventually(b)))


# --------------------------------------------------------------------------------------------
# UP's nodes as PDDL text, for messages


def _term_text(node: Any) -> str:
    if node.is_object_exp():
        return str(node.object().name)
    if node.is_variable_exp():
        return f"?{node.variable().name}"
    if node.is_parameter_exp():
        return f"?{node.parameter().name}"
    return pddl_text(node)


def _variables_text(variables: Any) -> str:
    parts = []
    for v in variables:
        kind = str(v.type.name) if v.type.is_user_type() else str(v.type)
        parts.append(f"?{v.name}" if kind == "object" else f"?{v.name} - {kind}")
    return " ".join(parts)


_MODAL_WORDS = {
    "is_always": "always",
    "is_sometime": "sometime",
    "is_at_most_once": "at-most-once",
    "is_sometime_before": "sometime-before",
    "is_sometime_after": "sometime-after",
}
_CONNECTIVE_WORDS = {"is_and": "and", "is_or": "or", "is_not": "not", "is_implies": "imply",
                     "is_iff": "iff", "is_equals": "="}


def pddl_text(node: Any) -> str:
    """A UP expression (a constraint or a condition) as PDDL text; ``SometimeAfter(true, p)``
    is written ``(at end p)``, the constraint it stands for (see :func:`readable_by_up`)."""
    if node.is_bool_constant():
        return "true" if node.bool_constant_value() else "false"
    if node.is_fluent_exp():
        args = " ".join(_term_text(a) for a in node.args)
        return f"({node.fluent().name}{' ' + args if args else ''})"
    if node.is_sometime_after() and _is_true(node.arg(0)):
        return f"(at end {pddl_text(node.arg(1))})"
    for test, word in {**_MODAL_WORDS, **_CONNECTIVE_WORDS}.items():
        if getattr(node, test)():
            inner = (_term_text(a) for a in node.args) if word == "=" else (
                pddl_text(a) for a in node.args)
            return f"({word} {' '.join(inner)})"
    if node.is_forall() or node.is_exists():
        word = "forall" if node.is_forall() else "exists"
        return f"({word} ({_variables_text(node.variables())}) {pddl_text(node.arg(0))})"
    return str(node)


def _is_true(node: Any) -> bool:
    return bool(node.is_bool_constant() and node.bool_constant_value())


def _split(node: Any) -> Iterator[Any]:
    """A top-level constraint entry as its conjuncts (UP keeps ``(and c1 c2)`` as one)."""
    if node.is_and():
        for arg in node.args:
            yield from _split(arg)
    else:
        yield node


def _entries(problem: Any) -> list[Any]:
    from unified_planning.model import Problem

    if not isinstance(problem, Problem):
        raise InputError(f"expected a unified_planning Problem, got {type(problem).__name__}")
    return [part for entry in problem.trajectory_constraints for part in _split(entry)]


def constraint_texts(problem: Any) -> list[str]:
    """Each trajectory constraint of ``problem`` as PDDL text, ``and`` split into its parts,
    in order; ``true``/``false`` for those UP's simplification folded into a constant."""
    return [pddl_text(c) for c in _entries(problem)]


# --------------------------------------------------------------------------------------------
# Translation


def _constant(value: bool) -> Formula:
    return TRUE if value else FALSE


def _all(parts: Iterable[Formula]) -> Formula:
    """The conjunction, with the constants that equalities and empty quantifiers give
    folded away (``(exists (?b) (= ?b b1))`` grounds to ``false | true | false``)."""
    kept: list[Formula] = []
    for part in parts:
        if isinstance(part, Constant):
            if not part.value:
                return FALSE
            continue
        kept.append(part)
    return conj(*kept)


def _any(parts: Iterable[Formula]) -> Formula:
    kept: list[Formula] = []
    for part in parts:
        if isinstance(part, Constant):
            if part.value:
                return TRUE
            continue
        kept.append(part)
    return disj(*kept)


class _Translator:
    """One constraint's translation; ``text`` names it in every error."""

    def __init__(self, problem: Any, constraint: Any) -> None:
        self.problem = problem
        self.text = pddl_text(constraint)

    def fail(self, reason: str) -> UnsupportedConstraint:
        return UnsupportedConstraint(self.text, reason)

    def groundings(self, variables: Any, binding: Mapping[Any, str]
                   ) -> Iterator[dict[Any, str]]:
        """Every assignment of objects (of each variable's type, subtypes included)."""
        assignments: list[dict[Any, str]] = [dict(binding)]
        for v in variables:
            if not v.type.is_user_type():
                raise self.fail(f"variable ?{v.name} has type {v.type}; only object types "
                                "can be quantified over")
            names = [o.name for o in self.problem.objects(v.type)]
            assignments = [{**a, v: name} for a in assignments for name in names]
        yield from assignments

    def constraint(self, node: Any, binding: Mapping[Any, str]) -> Formula:
        if node.is_bool_constant():
            return TRUE if node.bool_constant_value() else FALSE
        if node.is_and():
            return conj(*(self.constraint(a, binding) for a in node.args))
        if node.is_forall():
            return conj(*(self.constraint(node.arg(0), b)
                          for b in self.groundings(node.variables(), binding)))
        if node.is_always():
            return always(self.condition(node.arg(0), binding, 0))
        if node.is_sometime():
            return sometime(self.condition(node.arg(0), binding, 0))
        if node.is_at_most_once():
            return at_most_once(self.condition(node.arg(0), binding, 0))
        if node.is_sometime_before():
            a, b = (self.condition(x, binding, 0) for x in node.args)
            return sometime_before(a, b)
        if node.is_sometime_after():
            if _is_true(node.arg(0)):
                return at_end(self.condition(node.arg(1), binding, 0))
            a, b = (self.condition(x, binding, 0) for x in node.args)
            return sometime_after(a, b)
        raise self.fail("not a PDDL3 trajectory constraint (always, sometime, at end, "
                        "at-most-once, sometime-before, sometime-after, and, forall)")

    def condition(self, node: Any, binding: Mapping[Any, str], depth: int) -> Formula:
        """A state condition: a boolean combination of ground atoms."""
        if depth > MAX_FORMULA_DEPTH:
            raise self.fail(f"its conditions nest more than {MAX_FORMULA_DEPTH} levels deep")
        below = depth + 1
        if node.is_bool_constant():
            return TRUE if node.bool_constant_value() else FALSE
        if node.is_fluent_exp():
            fluent = node.fluent()
            if not fluent.type.is_bool_type():
                raise self.fail(f"{pddl_text(node)} is a {fluent.type} fluent; only boolean "
                                "fluents (predicates) are supported")
            return Prop(Atom(fluent.name, tuple(self.name(a, binding) for a in node.args)))
        if node.is_not():
            inner = self.condition(node.arg(0), binding, below)
            return _constant(not inner.value) if isinstance(inner, Constant) else Not(inner)
        if node.is_and():
            return _all(self.condition(a, binding, below) for a in node.args)
        if node.is_or():
            return _any(self.condition(a, binding, below) for a in node.args)
        if node.is_implies():
            left, right = (self.condition(a, binding, below) for a in node.args)
            return Implies(left, right)
        if node.is_iff():
            left, right = (self.condition(a, binding, below) for a in node.args)
            return Equiv(left, right)
        if node.is_equals():
            first, second = (self.name(a, binding) for a in node.args)
            return _constant(first == second)
        if node.is_forall() or node.is_exists():
            parts = (self.condition(node.arg(0), b, below)
                     for b in self.groundings(node.variables(), binding))
            return _all(parts) if node.is_forall() else _any(parts)
        if any(getattr(node, test)() for test in _MODAL_WORDS):
            raise self.fail(f"{pddl_text(node)} is a modal operator inside another one; "
                            "PDDL3 does not nest them (and UP's remover cannot compile it)")
        raise self.fail(f"{pddl_text(node)} is not a boolean combination of atoms "
                        "(numeric and object-valued expressions are not supported)")

    def name(self, node: Any, binding: Mapping[Any, str]) -> str:
        """The object a term denotes."""
        if node.is_object_exp():
            return str(node.object().name)
        if node.is_variable_exp() and node.variable() in binding:
            return binding[node.variable()]
        raise self.fail(f"{_term_text(node)} is not an object (nor a variable of a "
                        "quantifier around it)")


def constraints_formula(problem: Any) -> Formula | None:
    """The conjunction of ``problem``'s trajectory constraints as one LTLf formula (see the
    module docstring for each constraint's meaning), or None when it has none.

    Constraints that UP folded into ``true`` are left out (the formula is ``true`` when all
    were); one folded into ``false`` makes the formula ``false``. Anything that cannot be
    translated exactly raises :class:`UnsupportedConstraint` naming it.
    """
    entries = _entries(problem)
    if not entries:
        return None
    parts: list[Formula] = []
    for entry in entries:
        formula = _Translator(problem, entry).constraint(entry, {})
        if not (isinstance(formula, Constant) and formula.value):
            parts.append(formula)
    if any(isinstance(p, Constant) and not p.value for p in parts):
        return FALSE
    return conj(*parts)


