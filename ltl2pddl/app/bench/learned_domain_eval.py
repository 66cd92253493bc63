"""One evaluator for every learner: a learned domain judged from its PDDL text alone.

The learning sweep (``pddl_learning``) compares our learner with peers (SAM, macq) that
hand back nothing but a domain file. So that no learner is judged by code the others do not
go through, ours is exported to PDDL text as well (``exported_domain``, through
``ltl2pddl.io.pddl_writer``, as ``ltl2pddl learn`` writes it) and every learner's text is
then read, planned on and scored by the same functions here.

Pairing (``pair``). A learned domain is read with the *true* problem file. Only what a learned
domain cannot be expected to share with the true one is aligned, in the problem's text:

* the domain's name: the problem's ``(:domain ...)`` is set to the learned domain's;
* the true domain's constants the learned one does not declare are added to the problem's
  objects (our exporter declares as constants only objects its actions name, none for
  lifted rules, so transport's ``hub`` would be unknown);
* a learned domain without ``:types`` gets the problem's objects untyped.

Anything else that does not read is the learner's: the error is kept (``Unreadable``) and
names the problem.

Actions (``LearnedDomain.true_name``, ``to_true_plan``). Our learner names its rules
``<operator>_<k>`` and exports each as an action, an operator learned as several rules as
several actions, with effect variables as extra parameters after the operator's own; the
exporter's maps say which action is which operator, and ``exported_domain`` keeps that map
(PDDL action name -> true action). A peer keeps the true names: its map is empty, and a name
is then its own. Either way a learned action's first ``n`` parameters are the true action's
``n`` arguments, so one function maps both kinds of plans back.

Plans (``plan_outcome``): the paired problem is solved (Fast Downward by default), the plan
mapped to the true problem's actions and checked by UP's validator on the true domain and
problem; an invalid plan is named by its first failing step (``first_failure``), replayed on
the true domain's rules.

Held-out successors (``SuccessorModel``): for a true transition (s, a, s'), every learned
action mapped to a's operator and every binding of its extra parameters under which its
precondition holds in s gives a successor (delete, then add, as PDDL); none gives s itself
(a failed operator leaves the state as it was). The transition counts as predicted when the
successors are exactly {s'}: a planner may pick any applicable grounding, so a domain that
allows two outcomes predicts neither. The learned actions are read into our rules
(``model_from_up``: STRIPS with negative and existential preconditions, the fragment our
learner writes) and joined against an index of the state, never grounded; a learned domain
outside that fragment is simulated by UP's ``SequentialSimulator`` instead (slower, exact for
whatever UP simulates).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Rule, StateIndex
from ltl2pddl.core.symbols import Atom, GroundAction, State, Transition, Universe
from ltl2pddl.errors import InputError, Ltl2pddlError, UnknownName

if TYPE_CHECKING:  # unified-planning is imported by the functions that use it
    from unified_planning.model import Problem
    from unified_planning.plans import SequentialPlan

__all__ = ["LearnedDomain", "PlanOutcome", "SuccessorModel", "TrueProblem", "Unreadable",
           "domain_size", "exported_domain", "first_failure", "for_problem", "pair", "plan_outcome",
           "successor_accuracy", "to_true_plan"]


class Unreadable(InputError):
    """A learned domain that UP cannot read with a true problem (the reason in the text)."""


@dataclass(frozen=True)
class LearnedDomain:
    """A learned domain's PDDL text, and which true action each of its actions stands for.

    ``actions``: PDDL action name (lower case) -> true action name, for a learner whose
    names are not the true ones (ours: ``load_1``, ``load_2`` -> ``load``); a name not in
    it is taken to be the true action's own (the peers)."""

    text: str
    actions: Mapping[str, str] = field(default_factory=dict)
    model: LearnedModel | None = field(default=None, compare=False, repr=False)
    """Ours: the model the text was exported from, so that each problem is planned on it
    without what that problem's invariants make redundant (``for_problem``)."""

    def true_name(self, action: str) -> str:
        return self.actions.get(action.lower(), action)


@dataclass(frozen=True)
class TrueProblem:
    """One problem of the true domain: its file's text and UP's reading with that domain."""

    name: str
    text: str
    problem: Problem = field(repr=False, compare=False)

    @cached_property
    def declared_objects(self) -> frozenset[str]:
        """The names in the problem file's ``(:objects ...)``; the true problem's other
        objects are the domain's constants."""
        return frozenset(name.lower() for name, _ in _objects(_without_comments(self.text)))


def exported_domain(model: LearnedModel, problem: Problem) -> LearnedDomain:
    """Our model as the PDDL text ``ltl2pddl learn`` writes, with its action map.

    ``problem`` (any problem of the true domain) gives the objects the exporter needs to
    check the types against; the domain text does not depend on which."""
    from ltl2pddl.io.pddl_reader import universe_from_up
    from ltl2pddl.io.pddl_writer import model_to_up_problem

    exported = model_to_up_problem(model, universe_from_up(problem, model.signature),
                                   frozenset())
    actions = {pddl.lower(): exported.actions[up].operator
               for pddl, up in exported.pddl_actions.items() if up in exported.actions}
    return LearnedDomain(exported.domain_pddl, actions, model)


def for_problem(learned: LearnedDomain, true: TrueProblem) -> LearnedDomain:
    """The domain a problem is planned on: ours without the kept literals the problem's
    start makes redundant (``core.invariants.without_implied``, as ``compile_product``
    does before every plan: the same plans, and a planner need not track depot's 470
    negative conditions); a peer's text as it is."""
    if learned.model is None:
        return learned
    from ltl2pddl.core.invariants import without_implied
    from ltl2pddl.io.pddl_reader import initial_state_from_up

    pruned = without_implied(learned.model, initial_state_from_up(true.problem))
    if pruned is learned.model:
        return learned
    return exported_domain(pruned, true.problem)


# ------------------------------------------------------------------------------ pairing

_COMMENT = re.compile(r";[^\n]*")
_DOMAIN_NAME = re.compile(r"\(\s*define\s*\(\s*domain\s+([^\s()]+)", re.IGNORECASE)
_PROBLEM_DOMAIN = re.compile(r"(\(\s*:domain\s+)[^\s()]+", re.IGNORECASE)
_OBJECTS = re.compile(r"\(\s*:objects\b([^()]*)\)", re.IGNORECASE)
_CONSTANTS = re.compile(r"\(\s*:constants\b([^()]*)\)", re.IGNORECASE)
_TYPES = re.compile(r"\(\s*:types\b([^()]*)\)", re.IGNORECASE)


def _without_comments(text: str) -> str:
    return _COMMENT.sub("", text)


def _typed_names(body: str) -> list[tuple[str, str | None]]:
    """``a b - t c`` as [(a, t), (b, t), (c, None)]: PDDL's typed lists."""
    out: list[tuple[str, str | None]] = []
    pending: list[str] = []
    words = iter(body.split())
    for word in words:
        if word == "-":
            kind = next(words, None)
            out += [(name, kind) for name in pending]
            pending = []
        else:
            pending.append(word)
    return out + [(name, None) for name in pending]


def _objects(text: str) -> list[tuple[str, str | None]]:
    found = _OBJECTS.search(text)
    return _typed_names(found.group(1)) if found else []


@dataclass(frozen=True)
class _Header:
    """What pairing needs of a learned domain's text, read without UP."""

    name: str
    constants: frozenset[str]
    types: frozenset[str] | None
    """Declared type names (``object`` included); ``None``: an untyped domain."""

    @classmethod
    def of(cls, text: str) -> _Header:
        bare = _without_comments(text)
        name = _DOMAIN_NAME.search(bare)
        if name is None:
            raise Unreadable("the learned domain has no (define (domain NAME) ...)")
        constants = _CONSTANTS.search(bare)
        types = _TYPES.search(bare)
        return cls(name.group(1),
                   frozenset(n.lower() for n, _ in _typed_names(constants.group(1)))
                   if constants else frozenset(),
                   None if types is None else frozenset(
                       [n.lower() for n, _ in _typed_names(types.group(1))]
                       + [t.lower() for _, t in _typed_names(types.group(1)) if t]
                       + ["object"]))


def paired_problem_text(learned: LearnedDomain, true: TrueProblem) -> str:
    """The true problem's text, aligned with the learned domain (see the module doc)."""
    header = _Header.of(learned.text)
    text = _without_comments(true.text)
    text, renamed = _PROBLEM_DOMAIN.subn(lambda m: m.group(1) + header.name, text, count=1)
    if not renamed:
        raise Unreadable(f"{true.name}: the problem has no (:domain NAME)")
    objects: list[tuple[str, str | None]] = _objects(text)
    for obj in true.problem.all_objects:
        if obj.name.lower() not in true.declared_objects | header.constants:
            objects.append((obj.name, obj.type.name))  # a true constant the learned lacks
    if header.types is None:
        listed = " ".join(name for name, _ in objects)
    else:
        known = header.types
        listed = " ".join(f"{name} - {kind if kind and kind.lower() in known else 'object'}"
                          for name, kind in objects)
    block = f"(:objects {listed})"
    if _OBJECTS.search(text):
        return _OBJECTS.sub(lambda _: block, text, count=1)
    return _insert_after_domain(text, block) if objects else text


def _insert_after_domain(text: str, block: str) -> str:
    """``block`` right after the problem's ``(:domain NAME)``."""
    found = re.search(r"\(\s*:domain\s+[^\s()]+\s*\)", text, re.IGNORECASE)
    assert found is not None  # paired_problem_text renamed it
    return f"{text[:found.end()]}\n  {block}{text[found.end():]}"


def pair(learned: LearnedDomain, true: TrueProblem) -> Problem:
    """The learned domain read by UP with the true problem (aligned); ``Unreadable`` names
    UP's reason and the problem."""
    from ltl2pddl.io.pddl_reader import read_pddl_text

    text = paired_problem_text(learned, true)
    try:
        return read_pddl_text(learned.text, text, f"learned domain with {true.name}",
                              domain_path="the learned domain", problem_path=true.name)
    except Ltl2pddlError as error:
        raise Unreadable(_short(str(error))) from None


def _short(message: str, limit: int = 200) -> str:
    line = " ".join(message.split())
    return line if len(line) <= limit else line[: limit - 1] + "…"


# ------------------------------------------------------------------------------ plans


def to_true_plan(plan: SequentialPlan, learned: LearnedDomain, true: Problem) -> SequentialPlan:
    """A plan of the learned domain as a plan of the true problem: each action renamed to
    the true one it stands for, its first ``n`` arguments kept (``n`` the true action's
    parameters; the rest are our effect variables). ``UnknownName``: a step the true
    domain has no action for."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    steps = []
    for number, step in enumerate(plan.actions, 1):
        name = learned.true_name(step.action.name)
        if not true.has_action(name):
            raise UnknownName(f"step {number}: the learned action {step.action.name} stands "
                              f"for no action of the true domain")
        action = true.action(name)
        args = [p.object().name for p in step.actual_parameters]
        if len(args) < len(action.parameters):
            raise UnknownName(f"step {number}: {step.action.name} has {len(args)} parameters, "
                              f"{name} takes {len(action.parameters)}")
        steps.append(ActionInstance(action, [true.object(a)
                                             for a in args[: len(action.parameters)]]))
    return SequentialPlan(steps)


def first_failure(true: Problem, plan: SequentialPlan) -> str:
    """Where ``plan`` goes wrong on the true problem: the first step whose precondition is
    false there (and which literals), else that the goal is not reached."""
    from ltl2pddl.io.pddl_reader import (
        goal_atoms_from_up,
        initial_state_from_up,
        model_from_up,
        universe_from_up,
    )

    try:
        rules = {r.operator: r for r in model_from_up(true).rules}
    except Ltl2pddlError:
        return "not replayable on the true domain here (outside our STRIPS fragment)"
    universe = universe_from_up(true)
    state = initial_state_from_up(true)
    for number, step in enumerate(plan.actions, 1):
        rule = rules[step.action.name]
        args = [p.object().name for p in step.actual_parameters]
        binding = dict(zip((v for v, _ in rule.parameters), args, strict=True))
        index = StateIndex(state, universe)
        false = [lit for lit in rule.precondition if not lit.holds(index, binding)]
        shown = f"({' '.join([step.action.name, *args])})"
        if false:
            return (f"step {number} {shown}: "
                    f"{', '.join(_literal_text(lit, binding) for lit in false)} false")
        state = rule.outcomes[0].effect.apply(state, binding)
    try:
        missing = [a for a in goal_atoms_from_up(true) if a not in state]
    except Ltl2pddlError:
        return "goal not reached"
    return "goal not reached: " + ", ".join(_atom_text(a) for a in missing[:3])


def _atom_text(atom: Atom) -> str:
    return f"({' '.join([atom.predicate, *atom.args])})"


def _literal_text(literal: Any, binding: Mapping[str, str]) -> str:
    if literal.exists:
        return str(literal)
    atom = _atom_text(literal.atom.ground(binding))
    return atom if literal.positive else f"(not {atom})"


@dataclass(frozen=True)
class PlanOutcome:
    """One problem's plan on a learned domain: ``status`` is ``valid``, ``invalid`` (found,
    rejected on the true problem: ``failure`` says where), ``not found`` (the planner's
    status in ``failure``), ``unreadable`` or ``error``."""

    problem: str
    status: str
    steps: int | None = None
    failure: str = ""

    @property
    def found(self) -> bool:
        return self.status in ("valid", "invalid")


def plan_outcome(learned: LearnedDomain, paired: Problem, true: TrueProblem,
                 planner: str = "fast-downward", timeout: float = 60.0) -> PlanOutcome:
    """Solve the paired problem, map the plan back and validate it on the true problem."""
    from ltl2pddl.engines.solve import solve, validate_plan

    try:
        result = solve(paired, planner, timeout=timeout)
    except Ltl2pddlError as error:
        return PlanOutcome(true.name, "error", failure=_short(str(error)))
    if not result.solved or result.plan is None:
        reason = result.status.value + (f": {_short(result.message)}" if result.message else "")
        return PlanOutcome(true.name, "not found", failure=reason)
    steps = len(result.plan.actions)
    try:
        plan = to_true_plan(result.plan, learned, true.problem)
    except Ltl2pddlError as error:
        return PlanOutcome(true.name, "invalid", steps, _short(str(error)))
    ok, reason = validate_plan(true.problem, plan)
    if ok:
        return PlanOutcome(true.name, "valid", steps)
    where = first_failure(true.problem, plan)
    return PlanOutcome(true.name, "invalid", steps, where or _short(reason))


# ------------------------------------------------------------------------ successors


class SuccessorModel:
    """The successors a learned domain allows for a true ground action (module doc).

    Built from one paired problem (the rules are lifted; any problem of the domain gives
    the same); ``universe`` per call, that of the paired problem the state belongs to."""

    def __init__(self, paired: Problem, learned: LearnedDomain, true: Problem) -> None:
        from ltl2pddl.io.pddl_reader import model_from_up

        arity = {a.name: len(a.parameters) for a in true.actions}
        rules: dict[str, list[Rule]] = {}
        for rule in model_from_up(paired).rules:
            operator = learned.true_name(rule.name)
            if operator not in arity:
                continue  # an action that stands for nothing true never explains a step
            if rule.arity < arity[operator]:
                raise InputError(f"the learned action {rule.name} has {rule.arity} "
                                 f"parameters, {operator} takes {arity[operator]}")
            rules.setdefault(operator, []).append(replace(rule, operator=operator,
                                                          arity=arity[operator]))
        self.rules = rules

    def successors(self, state: State, action: GroundAction, universe: Universe) -> set[State]:
        index = StateIndex(state, universe)
        out: set[State] = set()
        for rule in self.rules.get(action.operator, ()):
            typed = all(universe.has(obj) and index.fits(obj, kind) for obj, (_, kind)
                        in zip(action.args, rule.parameters, strict=False))
            if not typed:
                continue  # PDDL grounds a parameter with objects of its type only
            effect = rule.outcomes[0].effect
            out.update(effect.apply(state, binding) for binding in rule.bindings(index, action))
        return out or {state}


class _SimulatedSuccessors:
    """``SuccessorModel``'s semantics through UP's simulator, for a learned domain outside
    our rules' fragment (equality, disjunction, ...): every grounding of the learned actions
    mapped to the operator, extra parameters over the objects of their types."""

    def __init__(self, paired: Problem, learned: LearnedDomain, true: Problem) -> None:
        from unified_planning.model.fluent import get_all_fluent_exp
        from unified_planning.shortcuts import SequentialSimulator

        from ltl2pddl.io.pddl_reader import atom_of

        self.problem = paired
        self.simulator = SequentialSimulator(problem=paired)
        self.fluents = {atom_of(f): f for fluent in paired.fluents
                        for f in get_all_fluent_exp(paired, fluent)}
        arity = {a.name: len(a.parameters) for a in true.actions}
        self.actions: dict[str, list[Any]] = {}
        for action in paired.actions:
            operator = learned.true_name(action.name)
            if operator in arity:
                self.actions.setdefault(operator, []).append((action, arity[operator]))
        self.em = paired.environment.expression_manager

    def successors(self, state: State, action: GroundAction) -> set[State]:
        from unified_planning.exceptions import UPInvalidActionError
        from unified_planning.model import UPState

        em = self.em
        values = {f: em.TRUE() if atom in state else em.FALSE()
                  for atom, f in self.fluents.items()}
        up_state = UPState(values, self.problem)
        out: set[State] = set()
        for learned, n in self.actions.get(action.operator, ()):
            given = [self.problem.object(a) for a in action.args]
            extra = [list(self.problem.objects(p.type)) for p in learned.parameters[n:]]
            heads = [p.type for p in learned.parameters[:n]]
            if any(not _is_of(obj.type, t) for obj, t in zip(given, heads, strict=True)):
                continue
            for combo in itertools.product(*extra):
                params = [em.ObjectExp(o) for o in [*given, *combo]]
                try:
                    after = self.simulator.apply(up_state, learned, params)
                except UPInvalidActionError:
                    after = None
                if after is not None:
                    out.add(frozenset(a for a, f in self.fluents.items()
                                      if after.get_value(f).bool_constant_value()))
        return out or {state}


def _is_of(kind: Any, wanted: Any) -> bool:
    while kind is not None:
        if kind == wanted:
            return True
        kind = kind.father
    return False


def successor_accuracy(learned: LearnedDomain, paired: Sequence[Problem],
                       held_out: Sequence[Iterable[Transition]], true: Problem
                       ) -> tuple[float, int, str]:
    """(fraction predicted, transitions, how) over ``held_out[i]``, transitions of the
    problem ``paired[i]`` was paired from; ``how`` is ``rules`` or ``simulator``."""
    from ltl2pddl.io.pddl_reader import UnsupportedPDDLFeature, universe_from_up

    hits = total = 0
    try:
        model = SuccessorModel(paired[0], learned, true)
    except UnsupportedPDDLFeature:
        for problem, transitions in zip(paired, held_out, strict=True):
            simulated = _SimulatedSuccessors(problem, learned, true)
            for t in transitions:
                total += 1
                hits += simulated.successors(t.state, t.action) == {t.next_state}
        return (hits / total if total else 0.0), total, "simulator"
    for problem, transitions in zip(paired, held_out, strict=True):
        universe = universe_from_up(problem)
        for t in transitions:
            total += 1
            hits += model.successors(t.state, t.action, universe) == {t.next_state}
    return (hits / total if total else 0.0), total, "rules"


def domain_size(paired: Problem) -> tuple[int, int]:
    """(actions, precondition literals) of a learned domain, read from UP's problem: the
    same count for every learner's text."""
    literals = 0
    for action in paired.actions:
        for condition in action.preconditions:
            literals += _count_literals(condition)
    return len(paired.actions), literals


def _count_literals(expr: Any) -> int:
    if expr.is_and():
        return sum(_count_literals(arg) for arg in expr.args)
    if expr.is_bool_constant() and expr.is_true():
        return 0
    return 1
