"""unified-planning problems read as our symbolic core: vocabulary, states and true rules.

A PDDL domain read by unified-planning (UP) gives what the project needs without any
learning: its vocabulary (``Signature``/``Universe``) and its *true* rules (a
ground-truth ``LearnedModel`` to test export and successor semantics against).
``skills.pddl.world.UPWorld`` builds on them a ``SymbolicWorld`` driven by UP's own
simulator, so that learners can be fed traces of a domain nobody on the project wrote.

Names are kept exactly as UP reports them (PDDL names, lower case, ``?`` dropped
from parameters), so a ground action read back from a plan can be matched against
the original problem by name.

Only the STRIPS fragment our operators can express is accepted: boolean fluents,
instantaneous actions, conjunctions of (possibly negated, possibly existential)
atoms over parameters, and unconditional add/delete effects. Anything else is
refused with a ``UnsupportedPDDLFeature`` that names the feature, rather than being
approximated silently.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from typing import Any

from unified_planning.io import PDDLReader
from unified_planning.model import FNode, InstantaneousAction, Problem
from unified_planning.model.fluent import get_all_fluent_exp

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.recursion import paren_depth, recursion_room
from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.symbols import (
    OBJECT_TYPE,
    Atom,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.errors import ArgumentTypeError, InputError
from ltl2pddl.io.files import FileFormatError, read_text
from ltl2pddl.io.pddl3_text import UnsupportedConstraint, readable_by_up

__all__ = [
    "UnsupportedPDDLFeature",
    "goal_atoms_from_up",
    "initial_state_from_up",
    "model_from_up",
    "read_pddl_problem",
    "read_pddl_text",
    "signature_from_up",
    "state_from_up",
    "universe_from_up",
    "action_precondition",
    "atom_of",
]


class UnsupportedPDDLFeature(InputError):
    """The UP problem uses something our operators cannot represent."""


# --------------------------------------------------------------------------- reading

_PREDICATES_RE = re.compile(r"\(\s*:predicates\b", re.IGNORECASE)
_VARIABLE_RE = re.compile(r"\?[^\s()]+")
_INNER_LIST_RE = re.compile(r"\([^()]*\)")


def _block_end(text: str, start: int) -> int:
    """Index of the parenthesis closing the list opened at ``start``, skipping comments."""
    depth = 0
    i = start
    while i < len(text):
        char = text[i]
        if char == ";":
            newline = text.find("\n", i)
            i = len(text) if newline < 0 else newline
            continue
        if char == "(":
            depth += 1
        elif char == ")":
            depth -= 1
            if depth == 0:
                return i
        i += 1
    raise InputError("unbalanced parentheses in the :predicates block")


def _dedupe_predicate_variables(domain_text: str) -> str:
    """Rename repeated variables in predicate declarations (``(in ?obj ?obj)``).

    UP 1.3's reader turns such a declaration into a fluent of arity 1 (the
    parameters go through a name-keyed map) and then fails on every use with two
    arguments; logistics00 declares ``(in ?obj ?obj)``. Declaration variable names
    carry no meaning in PDDL, so renaming the duplicates is exact.
    """
    match = _PREDICATES_RE.search(domain_text)
    if match is None:
        return domain_text
    end = _block_end(domain_text, match.start())
    block = re.sub(r";[^\n]*", "", domain_text[match.start() : end + 1])
    changed = False

    def fix(declaration: re.Match[str]) -> str:
        nonlocal changed
        seen: dict[str, int] = {}

        def rename(var: re.Match[str]) -> str:
            nonlocal changed
            key = var.group(0).lower()
            seen[key] = seen.get(key, 0) + 1
            if seen[key] == 1:
                return var.group(0)
            changed = True
            return f"{var.group(0)}_{seen[key]}"

        return _VARIABLE_RE.sub(rename, declaration.group(0))

    head = block[: match.end() - match.start()]
    fixed = head + _INNER_LIST_RE.sub(fix, block[len(head) :])
    if not changed:
        return domain_text
    return domain_text[: match.start()] + fixed + domain_text[end + 1 :]


def read_pddl_problem(
    domain_path: str | os.PathLike[str], problem_path: str | os.PathLike[str]
) -> Problem:
    """Read a PDDL domain and problem with UP, working around a UP 1.3 reader bug.

    Use this rather than ``PDDLReader().parse_problem`` for IPC files: logistics00
    does not load otherwise (see ``_dedupe_predicate_variables``).
    """
    for what, path in (("domain", domain_path), ("problem", problem_path)):
        if not isinstance(path, str | os.PathLike):
            raise ArgumentTypeError(f"read_pddl_problem: the {what} path must be a str or "
                                    f"a path, got {type(path).__name__}")
    return read_pddl_text(read_text(domain_path), read_text(problem_path),
                          domain_path=domain_path, problem_path=problem_path)


MAX_PDDL_DEPTH = 1000
"""The deepest parenthesis nesting read: ten times plan4past's output for a 64-step
sequence, and far below what would exhaust memory."""

READER_FRAMES_PER_LEVEL = 25
"""Python frames UP's reader (pyparsing) takes per parenthesis, with a margin: measured,
fewer than 20 (plan4past's output nested 69 deep reads at a limit of 1,500)."""


def read_pddl_text(domain_text: str, problem_text: str, label: str = "",
                   domain_path: Any = None, problem_path: Any = None) -> Problem:
    """``read_pddl_problem`` of texts; errors name the paths, or ``label`` where the texts
    came from (a learned model's export) when there are none."""
    domain_path = domain_path if domain_path is not None else f"{label or 'the'} domain"
    problem_path = problem_path if problem_path is not None else f"{label or 'the'} problem"
    domain_text = _dedupe_predicate_variables(domain_text)
    _check_domain_names(domain_text, problem_text, domain_path, problem_path)
    try:
        problem_text = readable_by_up(problem_text)  # PDDL3's `at end`, nested foralls
    except UnsupportedConstraint as error:
        raise UnsupportedConstraint(error.constraint, f"{error.reason} (in {problem_path})"
                                    ) from None
    depths = {domain_path: paren_depth(domain_text), problem_path: paren_depth(problem_text)}
    for path, deep in depths.items():
        if deep > MAX_PDDL_DEPTH:
            raise FileFormatError(f"{path} nests {deep} parentheses deep; at most "
                                  f"{MAX_PDDL_DEPTH} levels are read")
    depth = max(depths.values())
    try:
        with recursion_room(READER_FRAMES_PER_LEVEL * depth):
            return PDDLReader().parse_problem_string(domain_text, problem_text)
    except RecursionError:
        raise FileFormatError(f"{domain_path} or {problem_path} nests deeper ({depth} "
                              f"parentheses) than UP's PDDL reader allows") from None
    except Exception as exc:  # noqa: BLE001 - pyparsing's, UP's and Python's errors alike
        culprit = problem_path
        try:
            PDDLReader().parse_problem_string(domain_text)
        except Exception:  # noqa: BLE001 - the domain alone fails: it is the culprit
            culprit = domain_path
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise FileFormatError(f"{culprit}: not PDDL that unified-planning can read ({reason})"
                              ) from None


_DOMAIN_NAME = re.compile(r"\(\s*domain\s+([^\s()]+)", re.IGNORECASE)
_PROBLEM_DOMAIN = re.compile(r"\(\s*:domain\s+([^\s()]+)", re.IGNORECASE)


def _check_domain_names(domain_text: str, problem_text: str, domain_path: Any,
                        problem_path: Any) -> None:
    """A problem written for another domain is refused: UP's reader would pair them anyway."""
    declared = _DOMAIN_NAME.search(_without_comments(domain_text))
    wanted = _PROBLEM_DOMAIN.search(_without_comments(problem_text))
    if declared and wanted and declared.group(1).lower() != wanted.group(1).lower():
        raise FileFormatError(
            f"{problem_path} is a problem of domain {wanted.group(1)!r}, but {domain_path} "
            f"defines domain {declared.group(1)!r}")


def _without_comments(text: str) -> str:
    return re.sub(r";[^\n]*", "", text)


# ------------------------------------------------------------------------ checks

_ALLOWED_FEATURES = frozenset(
    {
        "ACTION_BASED",
        "FLAT_TYPING",
        "HIERARCHICAL_TYPING",
        # Condition kinds are checked structurally on actions (what goals use is
        # only goal_atoms_from_up's business).
        "NEGATIVE_CONDITIONS",
        "EXISTENTIAL_CONDITIONS",
        "DISJUNCTIVE_CONDITIONS",
        "EQUALITIES",
        "UNIVERSAL_CONDITIONS",
        # Costs do not change transitions; they are ignored (every step costs 1).
        "ACTIONS_COST",
        "PLAN_LENGTH",
        "STATIC_FLUENTS_IN_ACTIONS_COST",
        "INT_NUMBERS_IN_ACTIONS_COST",
        "REAL_NUMBERS_IN_ACTIONS_COST",
    }
)


def _check_supported(problem: Any) -> None:
    """Refuse anything outside the fragment our operators express, naming it."""
    if not isinstance(problem, Problem):
        raise UnsupportedPDDLFeature(
            f"expected a unified_planning Problem, got {type(problem).__name__}"
        )
    for fluent in problem.fluents:
        if not fluent.type.is_bool_type():
            raise UnsupportedPDDLFeature(
                f"fluent {fluent.name!r} has type {fluent.type}; only boolean fluents "
                f"(predicates) are supported, not numeric or object fluents"
            )
        for param in fluent.signature:
            if not param.type.is_user_type():
                raise UnsupportedPDDLFeature(
                    f"fluent {fluent.name!r} has a parameter of type {param.type}; "
                    f"only object-typed parameters are supported"
                )
    for action in problem.actions:
        if not isinstance(action, InstantaneousAction):
            kind = type(action).__name__  # DurativeAction, Process, Event, ...
            raise UnsupportedPDDLFeature(
                f"action {action.name!r} is a {kind}; only instantaneous actions are supported"
            )
        for param in action.parameters:
            if not param.type.is_user_type():
                raise UnsupportedPDDLFeature(
                    f"action {action.name!r} has parameter {param.name!r} of type "
                    f"{param.type}; only object-typed parameters are supported"
                )
        if action.simulated_effect is not None:
            raise UnsupportedPDDLFeature(f"action {action.name!r} has a simulated effect")
        _action_effects(action)
        action_precondition(action)
    extra = sorted(set(problem.kind.features) - _ALLOWED_FEATURES)
    if extra:
        readable = ", ".join(f.lower().replace("_", " ") for f in extra)
        raise UnsupportedPDDLFeature(
            f"problem {problem.name!r} uses unsupported features: {readable} ({', '.join(extra)})"
        )


def _type_name(up_type: Any) -> str:
    return str(up_type.name)


# ---------------------------------------------------------------- vocabulary

def signature_from_up(problem: Problem) -> Signature:
    """Types (with fathers; untyped domains are all ``object``), predicates and operators."""
    _check_supported(problem)
    parents: dict[str, str | None] = {OBJECT_TYPE: None}
    pending = [t for t in problem.user_types if t.name != OBJECT_TYPE]
    # Fathers first, so that the signature reads top-down like a PDDL :types block.
    while pending:
        progressed = False
        for up_type in list(pending):
            father = up_type.father
            father_name = OBJECT_TYPE if father is None else _type_name(father)
            if father_name in parents:
                parents[_type_name(up_type)] = father_name
                pending.remove(up_type)
                progressed = True
        if not progressed:  # pragma: no cover - UP rejects cyclic hierarchies itself
            raise UnsupportedPDDLFeature(f"cyclic type hierarchy among {pending}")
    predicates = tuple(
        Predicate(f.name, tuple(_type_name(p.type) for p in f.signature))
        for f in problem.fluents
    )
    operators = tuple(
        OperatorSignature(a.name, tuple((p.name, _type_name(p.type)) for p in a.parameters))
        for a in problem.actions
    )
    name = problem.name or "pddl"
    return Signature(name, predicates, operators, tuple(parents.items()))


def universe_from_up(problem: Problem, signature: Signature | None = None) -> Universe:
    """The problem's objects with their most specific types."""
    sig = signature if signature is not None else signature_from_up(problem)
    return Universe(sig, tuple(Object(o.name, _type_name(o.type)) for o in problem.all_objects))


def atom_of(fluent_exp: FNode) -> Atom:
    return Atom(fluent_exp.fluent().name, tuple(arg.object().name for arg in fluent_exp.args))


def initial_state_from_up(problem: Problem) -> State:
    """The atoms true initially (explicit values plus fluents whose default is true)."""
    _check_supported(problem)
    explicit = problem.explicit_initial_values
    atoms = {atom_of(f) for f, v in explicit.items() if v.bool_constant_value()}
    defaults = problem.fluents_defaults
    for fluent in problem.fluents:
        default = defaults.get(fluent)
        if default is not None and default.bool_constant_value():
            for fexp in get_all_fluent_exp(problem, fluent):
                value = explicit.get(fexp)
                if value is None or value.bool_constant_value():
                    atoms.add(atom_of(fexp))
    return frozenset(atoms)


def state_from_up(problem: Problem, up_state: Any) -> State:
    """The atoms true in a UP state (e.g. one returned by ``SequentialSimulator``).

    Reads every ground fluent, so it costs |objects|^arity per predicate: fine for
    checks, too slow per step (``UPWorld`` tracks its state incrementally instead).
    """
    atoms: set[Atom] = set()
    for fluent in problem.fluents:
        for fexp in get_all_fluent_exp(problem, fluent):
            if up_state.get_value(fexp).bool_constant_value():
                atoms.add(atom_of(fexp))
    return frozenset(atoms)


def _conjuncts(expr: FNode) -> Iterator[FNode]:
    if expr.is_and():
        for arg in expr.args:
            yield from _conjuncts(arg)
    else:
        yield expr


def goal_atoms_from_up(problem: Problem) -> tuple[Atom, ...]:
    """The goal as ground atoms; only conjunctions of positive atoms are accepted."""
    atoms: list[Atom] = []
    for goal in problem.goals:
        for part in _conjuncts(goal):
            if part.is_bool_constant() and part.is_true():
                continue
            if not part.is_fluent_exp() or not all(a.is_object_exp() for a in part.args):
                raise UnsupportedPDDLFeature(
                    f"goal part {part} of problem {problem.name!r} is not a positive ground "
                    f"atom; only conjunctions of positive atoms are supported as goals"
                )
            atoms.append(atom_of(part))
    return tuple(dict.fromkeys(atoms))


# ------------------------------------------------------------------ true model

def _lifted_atom(fexp: FNode, action: Any, where: str, variables: frozenset[str]) -> LiftedAtom:
    args: list[str] = []
    for arg in fexp.args:
        if arg.is_parameter_exp():
            args.append(arg.parameter().name)
        elif arg.is_variable_exp() and arg.variable().name in variables:
            args.append(arg.variable().name)
        elif arg.is_object_exp():
            raise UnsupportedPDDLFeature(
                f"action {action.name!r}: {where} {fexp} names the constant "
                f"{arg.object().name!r}; our operators take variables only"
            )
        else:
            raise UnsupportedPDDLFeature(
                f"action {action.name!r}: {where} {fexp} has a non-variable argument {arg}"
            )
    return LiftedAtom(fexp.fluent().name, tuple(args))


_NODE_FEATURES = {
    "is_or": "disjunctive precondition (or)",
    "is_equals": "equality precondition (=)",
    "is_forall": "universal precondition (forall)",
    "is_implies": "implication in precondition (imply)",
    "is_iff": "equivalence in precondition (iff)",
}


def _unsupported_condition(action: Any, expr: FNode) -> UnsupportedPDDLFeature:
    for test, feature in _NODE_FEATURES.items():
        if getattr(expr, test)():
            return UnsupportedPDDLFeature(
                f"action {action.name!r} has a {feature}: {expr}; only conjunctions of "
                f"[not] [exists] atoms are supported"
            )
    return UnsupportedPDDLFeature(
        f"action {action.name!r} has an unsupported precondition {expr}; only conjunctions "
        f"of [not] [exists] atoms are supported"
    )


def _literal(action: Any, expr: FNode) -> Literal | None:
    positive = True
    body = expr
    if body.is_not():
        positive = False
        body = body.arg(0)
    if body.is_bool_constant():
        if body.is_true() == positive:
            return None  # a trivially true conjunct
        raise UnsupportedPDDLFeature(f"action {action.name!r} has a constant-false precondition")
    if body.is_fluent_exp():
        atom = _lifted_atom(body, action, "precondition", frozenset())
        return Literal(atom, positive)
    if body.is_exists():
        inner = body.arg(0)
        if not inner.is_fluent_exp():
            raise UnsupportedPDDLFeature(
                f"action {action.name!r}: existential precondition {body} quantifies over "
                f"{inner}; only a single positive atom may be quantified"
            )
        parameters = {p.name for p in action.parameters}
        for var in body.variables():
            if var.name in parameters:
                raise UnsupportedPDDLFeature(
                    f"action {action.name!r}: existential variable {var.name!r} shadows a "
                    f"parameter"
                )
        names = frozenset(v.name for v in body.variables())
        atom = _lifted_atom(inner, action, "precondition", names)
        exists = tuple((v.name, _type_name(v.type)) for v in body.variables())
        return Literal(atom, positive, exists)
    raise _unsupported_condition(action, expr)


def action_precondition(action: Any) -> tuple[Literal, ...]:
    literals: list[Literal] = []
    for precondition in action.preconditions:
        for part in _conjuncts(precondition):
            literal = _literal(action, part)
            if literal is not None and literal not in literals:
                literals.append(literal)
    return tuple(literals)


def _action_effects(action: Any) -> Effect:
    add: set[LiftedAtom] = set()
    delete: set[LiftedAtom] = set()
    for effect in action.effects:
        if effect.is_conditional():
            raise UnsupportedPDDLFeature(
                f"action {action.name!r} has a conditional effect (when): {effect}"
            )
        if effect.is_forall():
            raise UnsupportedPDDLFeature(
                f"action {action.name!r} has a universal effect (forall): {effect}"
            )
        if not effect.is_assignment():
            raise UnsupportedPDDLFeature(
                f"action {action.name!r} has a numeric effect (increase/decrease): {effect}"
            )
        if not effect.value.is_bool_constant():
            raise UnsupportedPDDLFeature(
                f"action {action.name!r} assigns a non-constant value: {effect}"
            )
        atom = _lifted_atom(effect.fluent, action, "effect", frozenset())
        (add if effect.value.is_true() else delete).add(atom)
    return Effect(frozenset(add), frozenset(delete))


def model_from_up(problem: Problem) -> LearnedModel:
    """The domain's true rules: one deterministic ``Rule`` per action.

    PDDL keeps an atom that is both added and deleted (add wins); so does
    ``Effect.apply`` (delete then add), so both lists are kept as written.
    """
    signature = signature_from_up(problem)
    rules = []
    for action in problem.actions:
        params = tuple((p.name, _type_name(p.type)) for p in action.parameters)
        rules.append(
            Rule(
                name=action.name,
                operator=action.name,
                parameters=params,
                arity=len(params),
                precondition=action_precondition(action),
                outcomes=(Outcome(_action_effects(action), 1.0),),
            )
        )
    return LearnedModel(
        signature, tuple(rules), {"source": "unified_planning", "problem": problem.name}
    )
