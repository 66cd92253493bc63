"""An instruction's automaton compiled into any classical unified-planning problem.

This is the one product compiler: ``compile_automaton`` takes a UP ``Problem`` (read from a
user's PDDL files, built by a UP pipeline, or exported from a learned model by
``compile_product``) and returns the product problem with the map from its plans back to
the original problem's action instances, as UP's ``CompilerResult`` carries it.

Encoding (sound and complete for traces of domain actions):

* one 0-ary fluent per live automaton state (``aut-qN``), plus ``sync-pending`` and
  ``accepting``;
* every domain action requires ``¬sync-pending`` and sets it, so after each action
  exactly one *sync* action must run before the next;
* one sync action per automaton edge and guard conjunction: it requires
  ``sync-pending``, the source state and the guard's literals — evaluated on the
  state the domain action produced — and moves the automaton to the target;
* the automaton reads the label of the initial state at compile time: the initial
  automaton fluent is ``δ(q0, L(s0))``. So for a plan a1..an with states s0..sn the
  automaton reads L(s0) L(s1) ... L(sn), which is the convention of
  ``Automaton.accepts``;
* the goal is ``accepting ∧ ¬sync-pending``, and the problem's own goal unless the caller
  drops it: a plan must reach both.

States from which no accepting state can be reached are left out (no fluent, no sync
action into them), which lets planners prune dead ends at once. Only plain features beyond
the domain's own are used (negative preconditions on 0-ary fluents), so every engine that
reads the domain reads the product. The domain's actions keep their names, parameters,
conditions and effects (conditional and quantified ones alike); an action-cost metric keeps
their costs and prices the sync actions at 0, so optimal plans of the product are optimal
plans of the instruction.

A conjunction of automata (``ConjunctionAutomaton``, the parallel encoding) gets one set of
fluents and sync actions per conjunct: after each domain action the first automaton syncs,
then the second, and so on (``sync1-*``, ``sync2-*``), and the goal is that all accept.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Set
from dataclasses import dataclass, field
from typing import Any

from unified_planning.model import InstantaneousAction as UPInstantaneousAction
from unified_planning.model import Problem
from unified_planning.model.metrics import MinimizeActionCosts
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import And, BoolType, Fluent, InstantaneousAction, Int, Not

from ltl2pddl.compile.timeouts import ProductTimeout, size_advice
from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import InputError
from ltl2pddl.ltl.conjunction import ConjunctionAutomaton
from ltl2pddl.ltl.liveness import AutomatonLike, live_states
from ltl2pddl.ltl.progression import ProgressionAutomaton

__all__ = ["CompiledAutomaton", "ProductTimeout", "compile_automaton", "guard_atoms"]

Resolver = Callable[[Atom, str], Any]
"""(ground atom, where it stood) -> the UP fluent expression of the atom."""


@dataclass(frozen=True)
class CompiledAutomaton:
    """The product problem, and what reads its plans back in the original problem."""

    problem: Problem
    original: Problem
    automaton: AutomatonLike
    initial_automaton_state: int
    live_states: Set[int]
    sync_actions: int
    bookkeeping: frozenset[str]
    """Names of the product's sync actions: the automaton's moves, no domain action."""
    kept_goal: bool
    note: str = field(default="", repr=False)
    """One line for the written domain's header: what the compilation added."""

    def map_back_action_instance(self, instance: ActionInstance) -> ActionInstance | None:
        """The original problem's action instance for a product step; None for a sync step
        (UP's ``Plan.replace_action_instances`` drops those)."""
        name = instance.action.name
        if name in self.bookkeeping:
            return None
        original = self.original
        if not original.has_action(name):
            raise InputError(f"plan action {name!r} is neither a domain action of "
                             f"{original.name!r} nor one of the automaton's sync actions")
        objects = []
        for parameter in instance.actual_parameters:
            value = parameter.object().name if parameter.is_object_exp() else None
            if value is None or not original.has_object(value):
                raise InputError(f"plan step {instance}: {parameter} is not an object of "
                                 f"{original.name!r}")
            objects.append(original.object(value))
        return ActionInstance(original.action(name), objects)

    def map_back_plan(self, plan: SequentialPlan) -> SequentialPlan:
        """A product plan as a plan of the original problem (its domain actions only)."""
        mapped = plan.replace_action_instances(self.map_back_action_instance)
        assert isinstance(mapped, SequentialPlan)
        return mapped

    def compiler_result(self, engine_name: str = "ltl2pddl") -> Any:
        """The product as UP's ``CompilerResult``, for UP pipelines."""
        from unified_planning.engines import CompilerResult

        return CompilerResult(self.problem, self.map_back_action_instance, engine_name)


def guard_atoms(automaton: AutomatonLike) -> tuple[Atom, ...]:
    """Every atom the automaton's guards read (of every conjunct's automaton), in the order
    of the edges (a set's order would change from run to run); a progression automaton's
    atoms in sorted order."""
    if isinstance(automaton, ProgressionAutomaton):
        return tuple(sorted(automaton.atoms))
    parts = automaton.components if isinstance(automaton, ConjunctionAutomaton) else (automaton,)
    return tuple(dict.fromkeys(atom for part in parts for _, guard, _ in part.edges
                               for conjunction in guard for atom, _ in conjunction))


class _FreshNames:
    """Names for the added fluents and actions that no item of the problem has, also
    ignoring case (PDDL is case-insensitive: ``Accepting`` next to ``accepting`` would be
    one name in the written file)."""

    def __init__(self, problem: Problem) -> None:
        taken = [problem.name or ""]
        taken += [t.name for t in problem.user_types]
        taken += [f.name for f in problem.fluents]
        taken += [o.name for o in problem.all_objects]
        taken += [a.name for a in problem.actions]
        self._folded = {name.lower() for name in taken}

    def __call__(self, preferred: str) -> str:
        candidate, count = preferred, 0
        while candidate.lower() in self._folded:
            count += 1
            candidate = f"{preferred}_{count}"
        self._folded.add(candidate.lower())
        return candidate


def compile_automaton(
    problem: Problem,
    automaton: AutomatonLike,
    resolve: Resolver,
    *,
    start: int | None = None,
    keep_goal: bool = True,
    deadline: float | None = None,
    in_place: bool = False,
    fresh_name: Callable[[str], str] | None = None,
) -> CompiledAutomaton:
    """The product of ``problem`` and ``automaton``; see the module docstring.

    ``resolve`` gives the UP expression of each guard atom (``ProblemAtoms.resolve`` for a
    problem read from PDDL; the export's own map for a learned model). ``start`` is the
    automaton state when the run is already under way (replanning): it has read
    ``L(init)`` already, so it is used as it is instead of ``δ(q0, L(init))``. ``deadline``
    (``time.monotonic()``) stops a compilation that runs past it with ``ProductTimeout``.
    ``in_place`` adds to ``problem`` itself instead of a copy (the caller built it and
    wants no copy); ``fresh_name`` allocates names that no item of the problem has (by
    default, any name free in ``problem`` ignoring case).
    """
    product = problem if in_place else problem.clone()
    fresh = fresh_name if fresh_name is not None else _FreshNames(product)
    domain_actions = list(product.actions)
    for action in domain_actions:
        if not isinstance(action, UPInstantaneousAction):
            raise InputError(f"action {action.name!r} is a {type(action).__name__}; the "
                             f"product takes instantaneous actions only (classical planning)")
    expressions = _Expressions(resolve)
    if isinstance(automaton, ProgressionAutomaton):
        return _compile_linear(problem, product, automaton, fresh, expressions, start,
                               keep_goal, deadline)
    if start is not None:
        q_init = start
    if isinstance(automaton, ConjunctionAutomaton):
        components: tuple[AutomatonLike, ...] = automaton.components
        tags = [str(i) for i in range(1, len(components) + 1)]
    else:
        components, tags = (automaton,), [""]
    trackers = []
    for component, tag in zip(components, tags, strict=True):
        component_live = live_states(component)
        trackers.append((component, component_live,
                         _add_automaton_fluents(product, fresh, component_live, tag)))
    for action in domain_actions:
        for _, _, fluents in trackers:
            action.add_precondition(Not(fluents.pending()))
        action.add_effect(trackers[0][2].pending(), True)  # the first component syncs first
    syncs: list[str] = []
    for i, (component, component_live, fluents) in enumerate(trackers):
        after = trackers[i + 1][2] if i + 1 < len(trackers) else None
        syncs += _add_sync_actions(product, fresh, expressions, component, component_live,
                                   fluents, deadline, after)
    if start is None:  # after the syncs: their atoms are made first (see guard_atoms)
        label = frozenset(atom for atom in guard_atoms(automaton)
                          if _initially_true(problem, expressions(atom)))
        q_init = automaton.step(automaton.initial, label)
    starts = automaton.decode(q_init) if isinstance(automaton, ConjunctionAutomaton) else (
        q_init,)
    for (component, component_live, fluents), q in zip(trackers, starts, strict=True):
        if q in component_live:
            product.set_initial_value(fluents.states[q](), True)
            product.set_initial_value(fluents.accepting(), q in component.accepting)
    _price_syncs(product, syncs)
    if not keep_goal:
        product.clear_goals()
    product.add_goal(And(*(f.accepting() for _, _, f in trackers),
                         *(Not(f.pending()) for _, _, f in trackers)))
    if len(trackers) == 1:
        note = (f"product with an automaton of {len(trackers[0][1])} live states: "
                f"sync-* actions track it after every domain action")
    else:
        sizes = ", ".join(str(len(live)) for _, live, _ in trackers)
        note = (f"product with {len(trackers)} automata run side by side, one per conjunct "
                f"of the instruction ({sizes} live states): after every domain action "
                f"sync1-* tracks the first, then sync2-* the second, and so on")
    return CompiledAutomaton(product, problem, automaton, q_init, live_states(automaton),
                             len(syncs), frozenset(syncs), keep_goal, note)


def _compile_linear(problem: Problem, product: Problem, automaton: ProgressionAutomaton,
                    fresh: Callable[[str], str], expressions: _Expressions,
                    start: int | None, keep_goal: bool, deadline: float | None
                    ) -> CompiledAutomaton:
    """The linear encoding (``ltl2pddl.compile.linear``) of a formula's alternating
    automaton, in place of an automaton's states and edges."""
    from ltl2pddl.compile.linear import compile_linear

    if not keep_goal:
        product.clear_goals()
    encoding, reached = compile_linear(
        product, automaton, expressions, fresh,
        lambda atom: _initially_true(problem, expressions(atom)), start=start,
        deadline=deadline)
    syncs = list(encoding.sync_actions)
    if not any(isinstance(m, MinimizeActionCosts) for m in product.quality_metrics):
        # a plan carries one witness per eventuality seen, more on one branch of an OR
        # than on another, and the staged sync takes more steps for some obligations than
        # for others: unpriced, an optimal planner would count them
        product.add_quality_metric(MinimizeActionCosts({}, default=Int(1),
                                                       environment=product.environment))
    _price_syncs(product, syncs)
    if encoding.kind == "witness":
        note = (f"linear encoding, witnesses: {encoding.stages} eventualities, "
                f"{encoding.fluents} fluents, {len(syncs)} ltl-* actions, each run where "
                f"its eventuality is seen; no step-by-step processing")
    elif encoding.kind == "witness+staged":
        note = (f"linear encoding: witnesses for {encoding.witnesses} eventualities, and the "
                f"alternating automaton of the other conjuncts, {encoding.stages} "
                f"sub-formulas processed stage by stage after every domain action; "
                f"{encoding.fluents} fluents, {len(syncs)} ltl-* actions")
    else:
        note = (f"linear encoding of the formula's alternating automaton: {encoding.stages} "
                f"sub-formulas, {encoding.fluents} fluents, {len(syncs)} ltl-* actions; "
                f"after every domain action they process the obligations stage by stage")
    return CompiledAutomaton(product, problem, automaton, reached, automaton.live,
                             len(syncs), frozenset(syncs), keep_goal, note)


class _Expressions:
    """The guard atoms' UP expressions, each resolved once, when first needed."""

    def __init__(self, resolve: Resolver) -> None:
        self._resolve = resolve
        self._known: dict[Atom, Any] = {}

    def __call__(self, atom: Atom) -> Any:
        expr = self._known.get(atom)
        if expr is None:
            expr = self._known[atom] = self._resolve(atom, "the instruction")
        return expr


def _initially_true(problem: Problem, expression: Any) -> bool:
    """The atom's initial value; a fluent with neither a value nor a default is false, as
    PDDL's closed world has it."""
    try:
        value = problem.initial_value(expression)
    except Exception:  # noqa: BLE001 - UP raises its definition error for an unset value
        return False
    return bool(value.is_true())


@dataclass(frozen=True)
class _AutomatonFluents:
    """The 0-ary fluents that track the automaton inside the domain."""

    pending: Any
    accepting: Any
    states: dict[int, Any]
    tag: str = ""
    """Which conjunct's automaton ("" when there is one automaton)."""


def _add_automaton_fluents(problem: Problem, fresh: Callable[[str], str], live: Set[int],
                           tag: str = "") -> _AutomatonFluents:
    """Declare ``sync-pending``, ``accepting`` and one ``aut-qN`` per live state, all false
    (with ``tag``, the automaton of one conjunct: ``sync-pending-2``, ``accepting-2``,
    ``aut2-qN``)."""
    suffix = f"-{tag}" if tag else ""
    pending = Fluent(fresh(f"sync-pending{suffix}"), BoolType())
    accepting = Fluent(fresh(f"accepting{suffix}"), BoolType())
    problem.add_fluent(pending, default_initial_value=False)
    problem.add_fluent(accepting, default_initial_value=False)
    states = {}
    for q in sorted(live):
        states[q] = Fluent(fresh(f"aut{tag}-q{q}"), BoolType())
        problem.add_fluent(states[q], default_initial_value=False)
    return _AutomatonFluents(pending, accepting, states, tag)


def _add_sync_actions(
    problem: Problem, fresh: Callable[[str], str], expressions: _Expressions,
    automaton: AutomatonLike, live: Set[int], fluents: _AutomatonFluents,
    deadline: float | None = None, after: _AutomatonFluents | None = None,
) -> list[str]:
    """One sync action per edge between live states and guard conjunction; their names.
    With ``after``, each hands on to that automaton's sync (the next conjunct's)."""
    names: list[str] = []
    edges = list(automaton.edges)
    for done, (src, guard, dst) in enumerate(edges):
        if deadline is not None and time.monotonic() > deadline:
            raise ProductTimeout(
                f"the time was up while compiling the product, after {done} of the "
                f"automaton's {len(edges)} edges ({len(live)} live states)"
                f"{size_advice(len(live))}")
        if src not in live or dst not in live:
            continue
        for k, conjunction in enumerate(guard):
            act = _sync_action(fresh, expressions, automaton, fluents, src, dst, k,
                               conjunction, after)
            problem.add_action(act)
            names.append(act.name)
    return names


def _sync_action(
    fresh: Callable[[str], str],
    expressions: _Expressions,
    automaton: AutomatonLike,
    fluents: _AutomatonFluents,
    src: int,
    dst: int,
    k: int,
    conjunction: Iterable[tuple[Atom, bool]],
    after: _AutomatonFluents | None = None,
) -> InstantaneousAction:
    """Move the automaton from ``src`` to ``dst`` when the state just produced satisfies the
    guard's ``k``-th conjunction, and clear ``sync-pending`` (setting ``after``'s)."""
    act = InstantaneousAction(fresh(f"sync{fluents.tag}-q{src}-q{dst}-{k}"))
    act.add_precondition(fluents.pending())
    act.add_precondition(fluents.states[src]())
    for atom, positive in conjunction:
        expr = expressions(atom)
        act.add_precondition(expr if positive else Not(expr))
    act.add_effect(fluents.pending(), False)
    if after is not None:
        act.add_effect(after.pending(), True)
    if src != dst:
        act.add_effect(fluents.states[src](), False)
        act.add_effect(fluents.states[dst](), True)
    if (src in automaton.accepting) != (dst in automaton.accepting):
        act.add_effect(fluents.accepting(), dst in automaton.accepting)
    return act


def _price_syncs(problem: Problem, syncs: list[str]) -> None:
    """An action-cost metric prices the sync actions at 0: they are bookkeeping, and a cost
    on them would make the product's optimum another plan than the instruction's."""
    metrics = list(problem.quality_metrics)
    if not any(isinstance(m, MinimizeActionCosts) for m in metrics):
        return
    problem.clear_quality_metrics()
    for metric in metrics:
        if isinstance(metric, MinimizeActionCosts):
            costs: dict[Any, Any] = dict(metric.costs)
            costs.update({problem.action(name): Int(0) for name in syncs})
            metric = MinimizeActionCosts(costs, default=metric.default,
                                         environment=problem.environment)
        problem.add_quality_metric(metric)
