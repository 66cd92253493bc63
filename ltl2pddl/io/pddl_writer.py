"""A learned model as PDDL, written by unified-planning's ``PDDLWriter``.

Going through UP rather than printing PDDL ourselves buys a writer that already
knows PDDL's naming rules and a problem object that UP's planners (Fast Downward,
pyperplan, ...) and its ``PlanValidator`` accept directly.

What the export changes, and where it says so:

* Each rule becomes its own action. A planner may use any applicable one, whereas
  ``LearnedModel`` uses the first rule that matches; for learned rules that are
  disjoint (the usual case) this is the same.
* A rule with several outcomes is determinised to its most likely outcome that
  changes the state; a comment at the top of domain.pddl says which and how likely.
* Names: our names are case-sensitive (``At``, ``HasKey``), PDDL's are not, and
  some words are reserved. The writer lowercases every name, appends ``_`` to
  keywords and ``_0``, ``_1``, ... on collisions (``At`` next to ``at`` becomes
  ``at_0``). ``ExportedProblem`` keeps both maps, so plans read back correctly
  whether they name UP items (a UP planner) or PDDL names (a plan file).
* An untyped model (only ``object``) is written without types at all: the ``pddl``
  package rejects ``?x - object`` when no ``:types`` are declared, and UP would
  write exactly that.
"""

from __future__ import annotations

import functools
import os
import re
from collections import OrderedDict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from unified_planning.exceptions import UPTypeError
from unified_planning.io import PDDLWriter
from unified_planning.model import Problem
from unified_planning.shortcuts import (
    BoolType,
    Exists,
    Fluent,
    InstantaneousAction,
    Not,
    Object,
    UserType,
    Variable,
)

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import LiftedAtom, Outcome, Rule
from ltl2pddl.core.symbols import OBJECT_TYPE, Atom, Signature, State, Universe
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

__all__ = [
    "ExportedAction",
    "ExportedProblem",
    "model_to_up_problem",
    "write_pddl",
]


class ExportedAction(NamedTuple):
    """Which rule a UP action came from, and how many of its parameters are arguments."""

    rule: str
    operator: str
    arity: int


class _Written(NamedTuple):
    """The writer's text of an export and the PDDL names it chose."""

    notes: tuple[str, ...]
    domain_pddl: str
    problem_pddl: str
    pddl_actions: Mapping[str, str]
    pddl_objects: Mapping[str, str]


@dataclass(frozen=True)
class ExportedProblem:
    """A UP problem made from a model, with the maps needed to read plans back.

    ``domain_pddl``/``problem_pddl`` are the writer's text (the domain headed by the
    ``notes`` as ``;`` comments), produced once so that the PDDL names in
    ``pddl_actions``/``pddl_objects`` are the ones in the files. It is written on first
    use: a caller that hands ``problem`` to an in-process planner never needs it, and on
    a learned product writing it costs more than the search.
    Treat ``problem`` as read-only: the text is of the problem as it was when first read.
    """

    problem: Problem
    actions: Mapping[str, ExportedAction]
    up_objects: Mapping[str, str]
    rules: Mapping[str, Rule] = field(repr=False)
    universe: Universe = field(repr=False)
    bookkeeping: frozenset[str] = frozenset()
    """UP names of actions that are not domain actions (automaton updates); plans
    read back without them."""
    untyped: bool = field(default=False, repr=False)
    pending_notes: tuple[tuple[str, str], ...] = field(default=(), repr=False)
    """(UP action name or "", text): the notes before the writer has named the actions."""

    @property
    def object_names(self) -> Mapping[str, str]:
        """Our object name -> UP object name."""
        return {ours: up for up, ours in self.up_objects.items()}

    @functools.cached_property
    def _written(self) -> _Written:
        problem = self.problem
        writer = PDDLWriter(problem)
        domain_text = writer.get_domain()
        problem_text = writer.get_problem()
        if self.untyped:
            domain_text = _strip_object_typing(domain_text)
            problem_text = _strip_object_typing(problem_text)
        pddl_actions = {writer.get_pddl_name(a): a.name for a in problem.actions}
        pddl_objects = {writer.get_pddl_name(problem.object(up)): ours
                        for up, ours in self.up_objects.items()}
        notes = tuple(
            text + (f" (PDDL action {writer.get_pddl_name(problem.action(a))})" if a else "")
            for a, text in self.pending_notes
        )
        if notes:
            domain_text = "\n".join([f"; {note}" for note in notes] + [domain_text])
        return _Written(notes, domain_text, problem_text, pddl_actions, pddl_objects)

    @property
    def notes(self) -> tuple[str, ...]:
        return self._written.notes

    @property
    def domain_pddl(self) -> str:
        return self._written.domain_pddl

    @property
    def problem_pddl(self) -> str:
        return self._written.problem_pddl

    @property
    def pddl_actions(self) -> Mapping[str, str]:
        """PDDL action name -> UP action name."""
        return self._written.pddl_actions

    @property
    def pddl_objects(self) -> Mapping[str, str]:
        """PDDL object name -> our object name."""
        return self._written.pddl_objects


# ------------------------------------------------------------------------ names

_UNSAFE = re.compile(r"[^0-9A-Za-z_-]")


def _pddl_safe(name: str) -> str:
    safe = _UNSAFE.sub("_", name)
    if not safe or not safe[0].isalpha():
        safe = f"a_{safe}"
    return safe


class _Names:
    """UP wants every type, fluent, object and action name distinct; allocate them."""

    def __init__(self) -> None:
        self._used: set[str] = set()
        self._folded: set[str] = set()

    def take(self, preferred: str, *, fold_case: bool = False) -> str:
        """``preferred`` or ``preferred_N``; with ``fold_case`` also unique ignoring case."""
        candidate = preferred
        count = 0
        while candidate in self._used or (fold_case and candidate.lower() in self._folded):
            count += 1
            candidate = f"{preferred}_{count}"
        self._used.add(candidate)
        self._folded.add(candidate.lower())
        return candidate


# ------------------------------------------------------------------------ export

def _types_in_use(model: LearnedModel, universe: Universe) -> set[str]:
    used = {t for p in model.signature.predicates for t in p.types}
    used |= {o.type for o in universe.objects}
    for rule in model.rules:
        used |= {t for _, t in rule.parameters}
        used |= {t for lit in rule.precondition for _, t in lit.exists}
    return used


def _up_types(
    signature: Signature, used: set[str], names: _Names
) -> tuple[dict[str, Any], bool]:
    """UserTypes for our types (fathers first); returns them and whether untyped."""
    parents = dict(signature.type_parents)
    custom = [t for t in signature.types if t != OBJECT_TYPE]
    for t in used:
        if t != OBJECT_TYPE and t not in parents:
            raise InputError(f"type {t!r} is used but not declared in signature {signature.name!r}")
    types: dict[str, Any] = {}
    if not custom:
        types[OBJECT_TYPE] = UserType(names.take(OBJECT_TYPE))
        return types, True
    # Our "object" is the root of every type. It needs a UP type only if something
    # is typed "object"; then the other roots hang under it so that such parameters
    # still accept every object (the writer prints it as "object_ - object").
    root = UserType(names.take(OBJECT_TYPE)) if OBJECT_TYPE in used else None
    if root is not None:
        types[OBJECT_TYPE] = root
    pending = list(custom)
    while pending:
        progressed = False
        for t in list(pending):
            parent = parents.get(t) or OBJECT_TYPE
            if parent == OBJECT_TYPE:
                father = root
            elif parent in types:
                father = types[parent]
            else:
                continue
            types[t] = UserType(names.take(t), father)
            pending.remove(t)
            progressed = True
        if not progressed:
            raise InputError(f"type hierarchy of {signature.name!r} is cyclic or broken: {pending}")
    return types, False


def chosen_outcome(rule: Rule) -> Outcome | None:
    effectful = [o for o in rule.outcomes if not o.effect.is_empty()]
    if not effectful:
        return None
    return max(effectful, key=lambda o: o.probability)


def model_to_up_problem(
    model: LearnedModel,
    universe: Universe,
    init: State,
    goal: Iterable[Atom] | None = None,
    name: str | None = None,
) -> ExportedProblem:
    """One UP action per rule (most likely outcome), the universe, ``init`` and ``goal``.

    ``goal=None`` exports an empty goal (``(and)``), for callers that set the goal
    themselves (e.g. a product with an automaton).
    """
    return finish_export(build_export(model, universe, init, goal, name))


@dataclass
class ExportBuilder:
    """A UP problem under construction, with the maps from our names to UP items.

    ``compile_product`` adds the automaton's fluents and actions to one of these
    before it is written, so domain and product share one naming scheme.
    """

    problem: Problem
    names: _Names
    types: dict[str, Any]
    untyped: bool
    fluents: dict[str, Any]
    objects: dict[str, Any]
    actions: dict[str, ExportedAction]
    rules: dict[str, Rule]
    pending_notes: list[tuple[str, str]]
    universe: Universe
    bookkeeping: set[str] = field(default_factory=set)

    def ground(self, atom: Atom, where: str) -> Any:
        """The UP fluent expression of a ground atom of our vocabulary."""
        return _ground(atom, self.fluents, self.objects, where)

    def fresh_name(self, preferred: str) -> str:
        return self.names.take(_pddl_safe(preferred), fold_case=True)


def build_export(
    model: LearnedModel,
    universe: Universe,
    init: State,
    goal: Iterable[Atom] | None = None,
    name: str | None = None,
) -> ExportBuilder:
    """Everything of ``model_to_up_problem`` except writing the text."""
    signature = model.signature
    names = _Names()
    problem_name = _pddl_safe(name if name is not None else signature.name or "ltl2pddl")
    problem = Problem(problem_name)
    types, untyped = _up_types(signature, _types_in_use(model, universe), names)
    fluents = _add_fluents(problem, signature, names, types)
    objects = _add_objects(problem, universe, names, types)
    actions, rules, pending_notes = _add_rule_actions(problem, model, names, types, fluents)
    for atom in sorted(init):
        problem.set_initial_value(_ground(atom, fluents, objects, "initial state"), True)
    for atom in goal if goal is not None else ():
        problem.add_goal(_ground(atom, fluents, objects, "goal"))
    return ExportBuilder(problem, names, types, untyped, fluents, objects, actions, rules,
                         pending_notes, universe)


def _add_fluents(
    problem: Problem, signature: Signature, names: _Names, types: Mapping[str, Any]
) -> dict[str, Any]:
    """One Boolean fluent per predicate, false unless the initial state says otherwise."""
    fluents: dict[str, Any] = {}
    for predicate in signature.predicates:
        params = OrderedDict(
            (f"x{i}", types[declared_type(t, types)]) for i, t in enumerate(predicate.types, 1)
        )
        fluent = Fluent(names.take(predicate.name), BoolType(), params)
        problem.add_fluent(fluent, default_initial_value=False)
        fluents[predicate.name] = fluent
    return fluents


def _add_objects(
    problem: Problem, universe: Universe, names: _Names, types: Mapping[str, Any]
) -> dict[str, Any]:
    """One UP object per object of the universe, keyed by our name."""
    objects: dict[str, Any] = {}
    for obj in universe.objects:
        up_obj = Object(names.take(obj.name), types[declared_type(obj.type, types)])
        problem.add_object(up_obj)
        objects[obj.name] = up_obj
    return objects


FD_AXIOMS_NOTE = """\
Negated existential preconditions (not (exists ...)): Fast Downward turns them into
axioms, and its heuristics' default (axioms=approximate_negative_cycles) can take
exponential time on them. Run its heuristics with axioms=approximate_negative, e.g.
  fast-downward.py domain.pddl problem.pddl --search \\
    "let(hff,ff(axioms=approximate_negative),lazy_greedy([hff],preferred=[hff]))"
(ltl2pddl solve --planner fast-downward does this itself)."""


def _add_rule_actions(
    problem: Problem, model: LearnedModel, names: _Names, types: Mapping[str, Any],
    fluents: Mapping[str, Any],
) -> tuple[dict[str, ExportedAction], dict[str, Rule], list[tuple[str, str]]]:
    """One action per rule with an effect, operator by operator, with the notes that say what
    the export changed: (UP action name or "", text)."""
    known_operators = {op.name for op in model.signature.operators}
    strays = sorted({r.operator for r in model.rules} - known_operators)
    if strays:
        raise InputError(f"rules for operators not in the signature: {strays}")
    actions: dict[str, ExportedAction] = {}
    rules: dict[str, Rule] = {}
    pending_notes: list[tuple[str, str]] = []
    for op in model.signature.operators:
        if not model.rules_for(op.name):
            pending_notes.append(("", f"{op.name}: no rules, not exported"))
        for rule in model.rules_for(op.name):
            outcome = chosen_outcome(rule)
            if outcome is None:
                note = f"{rule.name}: not exported (no outcome changes the state)"
                pending_notes.append(("", note))
                continue
            action = _action(rule, outcome, names, types, fluents)
            problem.add_action(action)
            actions[action.name] = ExportedAction(rule.name, rule.operator, rule.arity)
            rules[action.name] = rule
            if len(rule.outcomes) > 1 or outcome.probability < 1.0:
                pending_notes.append((action.name, _determinised_note(rule, outcome)))
            if rule.kept_for_safety:
                kept = ", ".join(str(lit) for lit in rule.kept_for_safety)
                pending_notes.append((action.name, f"{rule.name}: kept for safety, required by "
                                      f"no failure in the data: {kept}"))
        if len(model.rules_for(op.name)) > 1:
            pending_notes.append(
                ("", f"{op.name}: {len(model.rules_for(op.name))} rules exported as separate "
                     f"actions; a planner may pick any applicable one, the model the first")
            )
    if any(not lit.positive and lit.exists for rule in rules.values()
           for lit in rule.precondition):
        pending_notes += [("", line) for line in FD_AXIOMS_NOTE.splitlines()]
    return actions, rules, pending_notes


def _determinised_note(rule: Rule, outcome: Outcome) -> str:
    """Say which outcome of a stochastic rule the action keeps, and what it drops."""
    text = (
        f"{rule.name}: exported most likely outcome (p={outcome.probability:.2f}) "
        f"of {len(rule.outcomes)} outcome{'s' if len(rule.outcomes) != 1 else ''}"
    )
    if rule.no_change_probability > 0:
        text += f", no change p={rule.no_change_probability:.2f}"
    return text


def finish_export(built: ExportBuilder) -> ExportedProblem:
    """The export, its text to be written on first use (``ExportedProblem``)."""
    return ExportedProblem(
        problem=built.problem,
        actions=built.actions,
        up_objects={up.name: ours for ours, up in built.objects.items()},
        rules=built.rules,
        universe=built.universe,
        bookkeeping=frozenset(built.bookkeeping),
        untyped=built.untyped,
        pending_notes=tuple(built.pending_notes),
    )


def declared_type(type_name: str, types: Mapping[str, Any]) -> str:
    """The UP type standing for ``type_name`` (in an untyped export, everything is object)."""
    if type_name in types:
        return type_name
    if list(types) == [OBJECT_TYPE]:
        return OBJECT_TYPE
    raise InputError(f"type {type_name!r} has no UP counterpart")


def _ground(atom: Atom, fluents: Mapping[str, Any], objects: Mapping[str, Any], where: str) -> Any:
    if atom.predicate not in fluents:
        raise InputError(f"{where}: {atom} uses unknown predicate {atom.predicate!r}")
    missing = [a for a in atom.args if a not in objects]
    if missing:
        raise InputError(f"{where}: {atom} names unknown objects {missing}")
    try:
        return fluents[atom.predicate](*(objects[a] for a in atom.args))
    except UPTypeError as exc:
        raise InputError(f"{where}: {atom} is ill-typed: {exc}") from None


def _action(
    rule: Rule,
    outcome: Outcome,
    names: _Names,
    types: Mapping[str, Any],
    fluents: Mapping[str, Any],
) -> Any:
    var_names = [v for v, _ in rule.parameters]
    if len(set(var_names)) != len(var_names):
        raise InputError(f"rule {rule.name!r} repeats a parameter name: {var_names}")
    params = OrderedDict((v, types[declared_type(t, types)]) for v, t in rule.parameters)
    action = InstantaneousAction(names.take(_pddl_safe(rule.name), fold_case=True), params)
    scope = {v: action.parameter(v) for v in var_names}
    _add_preconditions(action, rule, scope, types, fluents)
    effect = outcome.effect
    # An atom both deleted and added ends up true in PDDL and in Effect.apply;
    # writing only the add says the same without relying on that convention.
    for atom in sorted(effect.delete - effect.add):
        action.add_effect(_atom_expression(rule, atom, scope, fluents), False)
    for atom in sorted(effect.add):
        action.add_effect(_atom_expression(rule, atom, scope, fluents), True)
    return action


def _add_preconditions(
    action: Any,
    rule: Rule,
    scope: Mapping[str, Any],
    types: Mapping[str, Any],
    fluents: Mapping[str, Any],
) -> None:
    """The rule's precondition literals; quantified variables get names no parameter or
    earlier variable of the action has."""
    taken = set(scope)
    for literal in rule.precondition:
        local: dict[str, Any] = {}
        for var, type_name in literal.exists:
            fresh = var
            while fresh in taken:
                fresh = f"{fresh}_"
            taken.add(fresh)
            local[var] = Variable(fresh, types[declared_type(type_name, types)])
        expr = _atom_expression(rule, literal.atom, {**scope, **local}, fluents)
        if literal.exists:
            expr = Exists(expr, *local.values())
        action.add_precondition(expr if literal.positive else Not(expr))


def _atom_expression(
    rule: Rule, atom: LiftedAtom, variables: Mapping[str, Any], fluents: Mapping[str, Any]
) -> Any:
    """The UP expression of a lifted atom over the action's parameters and quantified
    variables (``variables``), with errors that name the rule."""
    if atom.predicate not in fluents:
        raise InputError(f"rule {rule.name!r}: unknown predicate {atom.predicate!r}")
    try:
        args = [variables[v] for v in atom.args]
    except KeyError as exc:
        raise InputError(
            f"rule {rule.name!r}: variable {exc.args[0]!r} in {atom} is neither a parameter "
            f"nor quantified"
        ) from None
    try:
        return fluents[atom.predicate](*args)
    except UPTypeError as exc:
        raise InputError(f"rule {rule.name!r}: {atom} is ill-typed for UP: {exc}") from None


_OBJECT_ANNOTATION = re.compile(r"(?<=\S) - object(?![\w-])")


def _strip_object_typing(text: str) -> str:
    """Turn UP's ``?x - object`` output for an untyped problem into untyped PDDL."""
    text = _OBJECT_ANNOTATION.sub("", text)
    return text.replace(" :typing", "", 1)


# ------------------------------------------------------------------------ files

def _comment_lines(comment: str | Iterable[str] | None) -> list[str]:
    if comment is None:
        return []
    lines = comment.splitlines() if isinstance(comment, str) else list(comment)
    return [f"; {line}".rstrip() for line in lines]


def write_pddl(
    exported: ExportedProblem,
    domain_path: str | os.PathLike[str],
    problem_path: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    comment: str | Iterable[str] | None = None,
) -> tuple[Path, Path]:
    """Write domain and problem atomically, ``comment`` on top of both as ``;`` lines.

    Both paths are checked before either is written, so a refusal leaves nothing
    half-exported.
    """
    domain, problem = Path(domain_path), Path(problem_path)
    if domain.resolve() == problem.resolve():
        raise InputError(f"domain and problem must be different files, got {domain} twice")
    if not overwrite:
        for target in (domain, problem):
            if target.exists():
                raise RefusingToOverwrite(
                    f"{target} already exists; pass --force (overwrite=True) to replace it"
                )
    header = _comment_lines(comment)
    domain_text = "\n".join(header + [exported.domain_pddl])
    problem_text = "\n".join(header + [exported.problem_pddl])
    atomic_write_text(domain, domain_text, overwrite=overwrite)
    atomic_write_text(problem, problem_text, overwrite=overwrite)
    return domain, problem


# ------------------------------------------------------------------------ plans


