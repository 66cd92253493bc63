"""unified-planning problems seen as our symbolic core, and as a world to explore.

A PDDL domain read by unified-planning (UP) gives three things the project needs
without any learning: its vocabulary (``Signature``/``Universe``), its *true* rules as
``LiftedOperator``s (a ground-truth ``LearnedModel`` to test export and successor
semantics against), and a ``SymbolicWorld`` driven by UP's own simulator, so that
learners can be fed traces of a domain nobody on the project wrote.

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
import random
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from unified_planning.exceptions import UPInvalidActionError
from unified_planning.io import PDDLReader
from unified_planning.model import FNode, InstantaneousAction, Problem
from unified_planning.model.fluent import get_all_fluent_exp
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import SequentialSimulator

from ltl2pddl.collect import collect_dataset
from ltl2pddl.dataset import Dataset
from ltl2pddl.model import LearnedModel
from ltl2pddl.operators import Effect, LiftedAtom, LiftedOperator, Literal, Outcome
from ltl2pddl.symbolic import (
    OBJECT_TYPE,
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.world import ExecutionResult

__all__ = [
    "UPWorld",
    "UnsupportedPDDLFeature",
    "goal_atoms_from_up",
    "initial_state_from_up",
    "model_from_up",
    "random_walk_dataset",
    "read_pddl_problem",
    "signature_from_up",
    "state_from_up",
    "universe_from_up",
    "up_plan_from_ground_actions",
]


class UnsupportedPDDLFeature(ValueError):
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
    raise ValueError("unbalanced parentheses in the :predicates block")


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
    domain_text = Path(domain_path).read_text(encoding="utf-8")
    problem_text = Path(problem_path).read_text(encoding="utf-8")
    return PDDLReader().parse_problem_string(
        _dedupe_predicate_variables(domain_text), problem_text
    )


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
        _action_precondition(action)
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


def _atom_of(fluent_exp: FNode) -> Atom:
    return Atom(fluent_exp.fluent().name, tuple(arg.object().name for arg in fluent_exp.args))


def initial_state_from_up(problem: Problem) -> State:
    """The atoms true initially (explicit values plus fluents whose default is true)."""
    _check_supported(problem)
    explicit = problem.explicit_initial_values
    atoms = {_atom_of(f) for f, v in explicit.items() if v.bool_constant_value()}
    defaults = problem.fluents_defaults
    for fluent in problem.fluents:
        default = defaults.get(fluent)
        if default is not None and default.bool_constant_value():
            for fexp in get_all_fluent_exp(problem, fluent):
                value = explicit.get(fexp)
                if value is None or value.bool_constant_value():
                    atoms.add(_atom_of(fexp))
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
                atoms.add(_atom_of(fexp))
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
            atoms.append(_atom_of(part))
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


def _action_precondition(action: Any) -> tuple[Literal, ...]:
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
    """The domain's true rules: one deterministic ``LiftedOperator`` per action.

    PDDL keeps an atom that is both added and deleted (add wins); so does
    ``Effect.apply`` (delete then add), so both lists are kept as written.
    """
    signature = signature_from_up(problem)
    rules = []
    for action in problem.actions:
        params = tuple((p.name, _type_name(p.type)) for p in action.parameters)
        rules.append(
            LiftedOperator(
                name=action.name,
                operator=action.name,
                parameters=params,
                arity=len(params),
                precondition=_action_precondition(action),
                outcomes=(Outcome(_action_effects(action), 1.0),),
            )
        )
    return LearnedModel(
        signature, tuple(rules), {"source": "unified_planning", "problem": problem.name}
    )


def up_plan_from_ground_actions(
    problem: Problem, actions: Iterable[GroundAction]
) -> SequentialPlan:
    """A UP plan for the problem the names came from (for ``PlanValidator``)."""
    instances = []
    for ground in actions:
        if not problem.has_action(ground.operator):
            raise KeyError(f"{ground}: problem {problem.name!r} has no action {ground.operator!r}")
        action = problem.action(ground.operator)
        objects = [problem.object(name) for name in ground.args]
        instances.append(ActionInstance(action, objects))
    return SequentialPlan(instances)


# ------------------------------------------------------------------------ world

@dataclass(frozen=True)
class _Grounding:
    """What UPWorld needs to run one ground action through UP, computed once."""

    action: Any
    parameters: tuple[FNode, ...]
    effects: tuple[tuple[Atom, FNode], ...]


class UPWorld:
    """A ``SymbolicWorld`` whose transitions are decided by UP's ``SequentialSimulator``.

    The world is deterministic and always starts from the problem's initial state.
    Our ``State`` is updated from the simulator's successor by reading back only the
    fluents the action's effects touch, which keeps a step cheap.

    ``local_actions`` asks the simulator (``is_applicable``) about the groundings not
    ruled out by *static* predicates (those no action changes: a false static
    precondition is false forever) — the pruning UP's own grounder does. We prune
    ourselves because UP 1.3's ``get_applicable_actions`` crashes on logistics (its
    pruning removes an object twice when a parameter occurs in two static
    preconditions). Applicability is then kept up to date incrementally: after a
    step only the groundings whose precondition mentions a changed atom are asked
    again (lazily, at the next ``local_actions``), since UP's answer depends on
    nothing else. ``check_local_actions`` asks about every candidate, for tests of
    that bookkeeping.

    UP counts a grounding its grounder finds meaningless (no effects at all) as
    inapplicable; ``model_from_up`` would call it a successful no-op. No IPC domain
    here has such an action.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._signature = signature_from_up(problem)
        self._universe = universe_from_up(problem, self._signature)
        self._simulator = SequentialSimulator(problem=problem)
        self._em = problem.environment.expression_manager
        self._up_objects = {o.name: o for o in problem.all_objects}
        self._preconditions = {a.name: _action_precondition(a) for a in problem.actions}
        self._initial_up_state = self._simulator.get_initial_state()
        self._initial_state = initial_state_from_up(problem)
        self._up_state = self._initial_up_state
        self._state = self._initial_state
        self._groundings: dict[GroundAction, _Grounding] = {}
        self._all: list[GroundAction] | None = None
        self._domains = {
            op.name: [self._universe.of_type(t) for _, t in op.parameters]
            for op in self._signature.operators
        }
        self._sizes = [
            (op.name, _product(len(d) for d in self._domains[op.name]))
            for op in self._signature.operators
        ]
        self._candidates = self._static_candidates()
        self._watch_atoms: dict[Atom, list[int]] = {}
        self._watch_predicates: dict[str, list[int]] = {}
        for i, ground in enumerate(self._candidates):
            atoms, predicates = self._precondition_keys(ground)
            for atom in atoms:
                self._watch_atoms.setdefault(atom, []).append(i)
            for predicate in predicates:
                self._watch_predicates.setdefault(predicate, []).append(i)
        self._initial_applicable: list[bool] | None = None
        self._applicable: list[bool] | None = None
        self._dirty: set[int] = set()

    # -- SymbolicWorld ------------------------------------------------------
    @property
    def universe(self) -> Universe:
        return self._universe

    @property
    def signature(self) -> Signature:
        return self._signature

    @property
    def up_state(self) -> Any:
        """The simulator's current state (for cross-checks with ``state_from_up``)."""
        return self._up_state

    def reset(self, seed: int | None = None) -> State:
        """Back to the initial state; ``seed`` is accepted for the protocol (deterministic)."""
        del seed
        self._up_state = self._initial_up_state
        self._state = self._initial_state
        self._applicable = (
            None if self._initial_applicable is None else list(self._initial_applicable)
        )
        self._dirty.clear()
        return self._state

    def labels(self) -> State:
        return self._state

    def local_actions(self) -> list[GroundAction]:
        """The ground actions applicable now, in a fixed order (reproducible sampling)."""
        if self._applicable is None:
            self._applicable = [self._is_applicable(g) for g in self._candidates]
            if self._state is self._initial_state:
                self._initial_applicable = list(self._applicable)
        elif self._dirty:
            for i in self._dirty:
                self._applicable[i] = self._is_applicable(self._candidates[i])
        self._dirty.clear()
        return [g for g, ok in zip(self._candidates, self._applicable, strict=True) if ok]

    def check_local_actions(self) -> list[GroundAction]:
        """``local_actions`` recomputed from scratch by the simulator (slow; for tests)."""
        return [g for g in self._candidates if self._is_applicable(g)]

    def all_actions(self) -> list[GroundAction]:
        """Every type-consistent grounding (built on first use: 10^5-10^6 for untyped depot)."""
        if self._all is None:
            self._all = [
                g for op in self._signature.operators for g in self._universe.groundings(op)
            ]
        return list(self._all)

    def execute(self, action: GroundAction) -> ExecutionResult:
        """Apply through the simulator; an inapplicable action leaves the world as it was."""
        grounding = self._grounding(action)
        try:
            successor = self._simulator.apply(
                self._up_state, grounding.action, grounding.parameters
            )
        except UPInvalidActionError:
            # UP raises (rather than returning None) for groundings its grounder
            # pruned, e.g. ones whose static preconditions are false.
            successor = None
        if successor is None:
            return ExecutionResult(self._state, False, 1.0)
        before = self._state
        atoms = set(before)
        for atom, fexp in grounding.effects:
            if successor.get_value(fexp).bool_constant_value():
                atoms.add(atom)
            else:
                atoms.discard(atom)
        self._up_state = successor
        self._state = frozenset(atoms)
        if self._applicable is not None:
            self._mark_dirty(before ^ self._state)
        return ExecutionResult(self._state, True, 1.0)

    # -- sampling -----------------------------------------------------------
    def action_count(self) -> int:
        """len(all_actions()) without building the list."""
        return sum(size for _, size in self._sizes)

    def sample_action(self, rng: random.Random) -> GroundAction:
        """A uniform draw from ``all_actions()`` that does not build the list."""
        return self.action_at(rng.randrange(self.action_count()))

    def action_at(self, index: int) -> GroundAction:
        """``all_actions()[index]``, decoded in the order ``Universe.groundings`` uses."""
        for name, size in self._sizes:
            if index < size:
                args: list[str] = []
                for domain in reversed(self._domains[name]):
                    index, pos = divmod(index, len(domain))
                    args.append(domain[pos])
                return GroundAction(name, tuple(reversed(args)))
            index -= size
        raise IndexError("action index out of range")

    # -- internals ----------------------------------------------------------
    def _is_applicable(self, ground: GroundAction) -> bool:
        grounding = self._grounding(ground)
        return bool(
            self._simulator.is_applicable(self._up_state, grounding.action, grounding.parameters)
        )

    def _mark_dirty(self, changed: frozenset[Atom]) -> None:
        """Remember whose applicability may have changed; asked on the next local_actions."""
        for atom in changed:
            self._dirty.update(self._watch_atoms.get(atom, ()))
            self._dirty.update(self._watch_predicates.get(atom.predicate, ()))

    def _precondition_keys(self, ground: GroundAction) -> tuple[set[Atom], set[str]]:
        """The atoms (and, for existential literals, predicates) UP's answer depends on."""
        op = self._signature.operator(ground.operator)
        binding = {v: o for (v, _), o in zip(op.parameters, ground.args, strict=True)}
        atoms: set[Atom] = set()
        predicates: set[str] = set()
        for literal in self._preconditions[ground.operator]:
            if literal.exists:
                predicates.add(literal.atom.predicate)
            else:
                atoms.add(literal.atom.ground(binding))
        return atoms, predicates

    def _grounding(self, ground: GroundAction) -> _Grounding:
        cached = self._groundings.get(ground)
        if cached is not None:
            return cached
        try:
            signature = self._signature.operator(ground.operator)
        except KeyError:
            raise ValueError(f"{ground}: unknown operator {ground.operator!r}") from None
        if len(ground.args) != signature.arity:
            raise ValueError(f"{ground}: {ground.operator} takes {signature.arity} arguments")
        for (var, type_name), obj in zip(signature.parameters, ground.args, strict=True):
            if not self._universe.has(obj) or not self._signature.is_subtype(
                self._universe.get(obj).type, type_name
            ):
                raise ValueError(f"{ground}: {obj!r} is not an object of type {type_name} ({var})")
        em = self._em
        action = self.problem.action(ground.operator)
        objects = [self._up_objects[name] for name in ground.args]
        params = tuple(em.ObjectExp(o) for o in objects)
        binding = {p.name: o for p, o in zip(action.parameters, objects, strict=True)}
        effects = []
        for effect in action.effects:
            fargs = [binding[a.parameter().name] for a in effect.fluent.args]
            fexp = em.FluentExp(effect.fluent.fluent(), [em.ObjectExp(o) for o in fargs])
            effects.append((_atom_of(fexp), fexp))
        grounding = _Grounding(action, params, tuple(dict.fromkeys(effects)))
        self._groundings[ground] = grounding
        return grounding

    def _static_candidates(self) -> list[GroundAction]:
        """Groundings whose static preconditions hold initially (hence always), in order."""
        static = {f.name for f in self.problem.get_static_fluents()}
        state = self._initial_state
        candidates: list[GroundAction] = []
        for op in self._signature.operators:
            index = {v: i for i, (v, _) in enumerate(op.parameters)}
            # checks[i]: static literals fully bound once parameter i is chosen
            checks: list[list[tuple[str, tuple[int, ...], bool]]] = [[] for _ in index]
            feasible = True
            for literal in self._preconditions[op.name]:
                if literal.exists or literal.atom.predicate not in static:
                    continue
                positions = tuple(index[v] for v in literal.atom.args)
                if not positions:
                    feasible &= (Atom(literal.atom.predicate) in state) == literal.positive
                    continue
                checks[max(positions)].append((literal.atom.predicate, positions, literal.positive))
            if feasible:
                domains = self._domains[op.name]
                candidates.extend(_ground_with_checks(op.name, domains, checks, state))
        return candidates


def _ground_with_checks(
    name: str,
    domains: Sequence[Sequence[str]],
    checks: Sequence[Sequence[tuple[str, tuple[int, ...], bool]]],
    state: State,
) -> Iterator[GroundAction]:
    """Type-consistent groundings in product order, pruned as soon as a check fails."""

    def extend(prefix: tuple[str, ...]) -> Iterator[GroundAction]:
        depth = len(prefix)
        if depth == len(domains):
            yield GroundAction(name, prefix)
            return
        for obj in domains[depth]:
            args = prefix + (obj,)
            if all(
                (Atom(pred, tuple(args[i] for i in pos)) in state) == positive
                for pred, pos, positive in checks[depth]
            ):
                yield from extend(args)

    return extend(())


def _product(sizes: Iterable[int]) -> int:
    total = 1
    for size in sizes:
        total *= size
    return total


# -------------------------------------------------------------------- datasets

def random_walk_dataset(
    problem: Problem | UPWorld,
    trajectories: int,
    max_steps: int,
    seed: int,
    local_probability: float = 0.5,
    *,
    progress: bool = False,
) -> Dataset:
    """Random exploration from the initial state, with failed operators on purpose.

    With probability ``local_probability`` a step picks uniformly among the
    applicable actions, otherwise uniformly among all type-consistent groundings
    (which mostly fail, so a learner sees what *not* to predict). A trajectory ends
    early at a dead end (no applicable action). Same seed, same dataset.
    """
    world = problem if isinstance(problem, UPWorld) else UPWorld(problem)
    data = collect_dataset(
        world, trajectories, max_steps, seed=seed, local_probability=local_probability,
        progress=progress, reset_seed=lambda _: 0, description="random walk",
    )
    data.metadata.update({"source": "random_walk", "problem": world.problem.name})
    return data

