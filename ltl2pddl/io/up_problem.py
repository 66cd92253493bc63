"""A user's classical planning problem (unified-planning) as the vocabulary of instructions.

An instruction over a PDDL domain names the problem's ground atoms with their PDDL names,
``car-at(car1,port2)``, ``deck-free()``. This module gives what parsing and compiling such
an instruction need of any UP ``Problem``, whatever its actions look like (conditional
effects, quantified or disjunctive conditions, action costs): the ``Universe`` the formula
parser checks atoms against (with the closest names when one is unknown), the map from an
atom to the problem's fluent expression, and the check that the problem is classical
planning, naming the PDDL requirement of what is not.

Unlike ``pddl_reader.signature_from_up`` (which also reads the actions as our STRIPS
rules, and so refuses conditional effects), nothing here looks inside an action.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from unified_planning.model import FNode, Problem

from ltl2pddl.core.symbols import (
    OBJECT_TYPE,
    Atom,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    Universe,
)
from ltl2pddl.errors import ArgumentTypeError, InputError, kind_of
from ltl2pddl.io.atoms import check_atom

__all__ = ["NotClassical", "ProblemAtoms", "check_classical", "problem_atoms"]


class NotClassical(InputError):
    """The problem uses a feature outside classical planning (numbers, time, processes)."""


# UP's kind features -> the PDDL requirement a user recognises.
_REFUSED_FEATURES = {
    "CONTINUOUS_TIME": ":durative-actions",
    "DISCRETE_TIME": ":durative-actions",
    "INTERMEDIATE_CONDITIONS_AND_EFFECTS": ":durative-actions",
    "EXTERNAL_CONDITIONS_AND_EFFECTS": ":durative-actions",
    "TIMED_EFFECTS": ":timed-initial-literals",
    "TIMED_GOALS": ":timed-initial-literals",
    "DURATION_INEQUALITIES": ":duration-inequalities",
    "SELF_OVERLAPPING": ":durative-actions",
    "PROCESSES": ":time (PDDL+ processes)",
    "EVENTS": ":time (PDDL+ events)",
    "INCREASE_CONTINUOUS_EFFECTS": ":time (PDDL+ continuous effects)",
    "DECREASE_CONTINUOUS_EFFECTS": ":time (PDDL+ continuous effects)",
    "NON_LINEAR_CONTINUOUS_EFFECTS": ":time (PDDL+ continuous effects)",
    "INT_FLUENTS": ":numeric-fluents",
    "REAL_FLUENTS": ":numeric-fluents",
    "NUMERIC_FLUENTS": ":numeric-fluents",
    "INCREASE_EFFECTS": ":numeric-fluents",
    "DECREASE_EFFECTS": ":numeric-fluents",
    "FLUENTS_IN_NUMERIC_ASSIGNMENTS": ":numeric-fluents",
    "STATIC_FLUENTS_IN_NUMERIC_ASSIGNMENTS": ":numeric-fluents",
    "OBJECT_FLUENTS": ":object-fluents",
    "FLUENTS_IN_OBJECT_ASSIGNMENTS": ":object-fluents",
    "STATIC_FLUENTS_IN_OBJECT_ASSIGNMENTS": ":object-fluents",
    "FLUENTS_IN_ACTIONS_COST": ":numeric-fluents (costs that change during the plan)",
    "FINAL_VALUE": ":numeric-fluents (a metric over a numeric fluent)",
    "MAKESPAN": ":durative-actions (a makespan metric)",
    "OVERSUBSCRIPTION": "oversubscription goals",
    "TEMPORAL_OVERSUBSCRIPTION": "oversubscription goals",
    "SIMULATED_EFFECTS": "simulated effects",
    "BOOL_FLUENT_PARAMETERS": "fluent parameters that are not objects",
    "BOUNDED_INT_FLUENT_PARAMETERS": "fluent parameters that are not objects",
    "BOOL_ACTION_PARAMETERS": "action parameters that are not objects",
    "BOUNDED_INT_ACTION_PARAMETERS": "action parameters that are not objects",
    "UNBOUNDED_INT_ACTION_PARAMETERS": "action parameters that are not objects",
    "REAL_ACTION_PARAMETERS": "action parameters that are not objects",
    "HIERARCHICAL": ":hierarchy (HTN)",
    "CONTINGENT": "contingent planning",
    "ACTION_BASED_MULTI_AGENT": ":multi-agent",
    "SCHEDULING": "scheduling",
    "TAMP": "task and motion planning",
    "UNDEFINED_INITIAL_NUMERIC": ":numeric-fluents",
}


def check_classical(problem: Any, where: str = "problem") -> Problem:
    """``problem`` itself, once it is a UP ``Problem`` of classical planning; otherwise the
    features outside it, each with the PDDL requirement that brings it in.

    Classical here is what Fast Downward and the product take: instantaneous actions over
    Boolean fluents, any conditions (negative, disjunctive, quantified, equality), conditional
    and universal effects, action costs from numbers or static functions, trajectory
    constraints (which the instruction's compilation takes over; UP counts ``always``
    among them as a state invariant).
    """
    if not isinstance(problem, Problem):
        raise ArgumentTypeError(f"{where} must be a unified_planning Problem, got "
                                f"{kind_of(problem)}")
    features = set(problem.kind.features)
    refused: dict[str, list[str]] = {}
    for feature in sorted(features):
        requirement = _REFUSED_FEATURES.get(feature)
        if requirement is not None:
            refused.setdefault(requirement, []).append(feature)
    if refused:
        parts = "; ".join(f"{requirement} ({', '.join(f.lower().replace('_', ' ') for f in fs)})"
                          for requirement, fs in refused.items())
        raise NotClassical(f"{where} {problem.name!r} is not classical planning: it uses "
                           f"{parts}; the instruction's compilation takes instantaneous actions "
                           f"over Boolean fluents (with action costs at most)")
    return problem


@dataclass(frozen=True)
class ProblemAtoms:
    """The problem's ground atoms as our ``Atom``s, and back to UP expressions.

    ``universe`` has the problem's Boolean fluents as predicates, its objects (constants
    included) with their types, and its actions' signatures; names are UP's (PDDL names, in
    lower case as UP's reader gives them), so ``Atom("car-at", ("car1", "port2"))``.
    """

    problem: Problem
    universe: Universe
    _fluents: dict[str, Any] = field(repr=False)
    """Lower-case name -> the fluent (PDDL names are case-insensitive)."""
    _objects: dict[str, Any] = field(repr=False)
    """Lower-case name -> the object."""

    def resolve(self, atom: Atom, where: str = "the instruction") -> FNode:
        """The fluent expression of a ground atom of ``universe`` (names matched ignoring
        case, as PDDL's are); an atom that does not fit is named with what would."""
        try:
            canonical = self.canonical(atom)
            check_atom(canonical, self.universe)
        except InputError as error:
            raise type(error)(f"{where}: {atom}: {error}") from None
        fluent = self._fluents[canonical.predicate.lower()]
        return fluent(*(self._objects[name.lower()] for name in canonical.args))

    def canonical(self, atom: Atom) -> Atom:
        """``atom`` with the problem's own spelling of its names (``At(R1)`` -> ``at(r1)``);
        names the problem does not have are kept as written, for the error to name."""
        predicate = self._fluents.get(atom.predicate.lower())
        args = []
        for name in atom.args:
            obj = self._objects.get(name.lower())
            args.append(obj.name if obj is not None else name)
        return Atom(predicate.name if predicate is not None else atom.predicate, tuple(args))

    def atom_of(self, expression: FNode) -> Atom:
        """Our atom for a ground fluent expression of the problem."""
        return Atom(expression.fluent().name,
                    tuple(arg.object().name for arg in expression.args))


def problem_atoms(problem: Problem) -> ProblemAtoms:
    """The vocabulary of ``problem`` (see ``ProblemAtoms``); numeric fluents, which cannot be
    atoms of an instruction, are left out."""
    parents: dict[str, str | None] = {OBJECT_TYPE: None}
    pending = [t for t in problem.user_types if t.name != OBJECT_TYPE]
    while pending:  # fathers first; UP refuses cyclic hierarchies itself
        progressed = False
        for up_type in list(pending):
            father = up_type.father
            father_name = OBJECT_TYPE if father is None else str(father.name)
            if father_name in parents:
                parents[str(up_type.name)] = father_name
                pending.remove(up_type)
                progressed = True
        if not progressed:
            raise InputError(f"problem {problem.name!r}: broken type hierarchy at {pending}")
    fluents = {f.name: f for f in problem.fluents if f.type.is_bool_type()
               and all(p.type.is_user_type() for p in f.signature)}
    predicates = tuple(Predicate(name, tuple(str(p.type.name) for p in f.signature))
                       for name, f in fluents.items())
    operators = tuple(
        OperatorSignature(a.name, tuple((p.name, str(p.type.name)) for p in a.parameters
                                        if p.type.is_user_type()))
        for a in problem.actions)
    signature = Signature(problem.name or "pddl", predicates, operators, tuple(parents.items()))
    objects = list(problem.all_objects)
    universe = Universe(signature, tuple(Object(o.name, str(o.type.name))
                                         for o in objects))
    return ProblemAtoms(problem, universe, {name.lower(): f for name, f in fluents.items()},
                        {o.name.lower(): o for o in objects})
