"""The instruction's automaton compiled into the domain: one classical planning problem.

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
* the goal is ``accepting ∧ ¬sync-pending``.

States from which no accepting state can be reached are left out (no fluent, no
sync action into them), which lets planners prune dead ends at once. Only plain
STRIPS features beyond the domain's own are used (negative preconditions on
0-ary fluents), so every engine that reads the domain reads the product.
"""

from __future__ import annotations

import math
import numbers
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable, Set
from dataclasses import dataclass
from typing import Any

from unified_planning.model.metrics import MinimizeActionCosts
from unified_planning.shortcuts import (
    And,
    BoolType,
    Fluent,
    InstantaneousAction,
    Int,
    IntType,
    Not,
)

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction, State, Universe
from ltl2pddl.errors import (
    ArgumentTypeError,
    EngineError,
    InputError,
    expect_float,
    expect_type,
    kind_of,
)
from ltl2pddl.io.atoms import AtomError, check_atom
from ltl2pddl.io.pddl_writer import (
    ExportBuilder,
    ExportedProblem,
    build_export,
    declared_type,
    finish_export,
)
from ltl2pddl.ltl.conjunction import ConjunctionAutomaton
from ltl2pddl.ltl.liveness import AutomatonLike, live_states


@dataclass(frozen=True)
class ProductProblem:
    """The product as a UP problem and PDDL text, with what is needed to read plans back."""

    exported: ExportedProblem
    automaton: AutomatonLike
    initial_state: State
    initial_automaton_state: int
    live_states: Set[int]
    sync_actions: int

    @property
    def problem(self) -> Any:
        return self.exported.problem


def compile_product(
    model: LearnedModel,
    universe: Universe,
    init: State,
    automaton: AutomatonLike,
    name: str = "ltl-task",
    start: int | None = None,
    costs: Callable[[GroundAction], float] | None = None,
    deadline: float | None = None,
) -> ProductProblem:
    """Build the product problem; see the module docstring for the encoding.

    ``start`` is the automaton state when the run is already under way (replanning):
    it has read ``L(init)`` already, so it is used as it is instead of ``δ(q0, L(init))``.
    ``costs`` prices each grounded operator (e.g. the skills' critic): the problem then
    minimises the total cost, through one static integer function per operator
    (``cost-Pick(?x)``) as PDDL's action costs require; sync actions cost nothing.
    ``deadline`` (``time.monotonic()``) stops a compilation that runs past it with
    ``ProductTimeout``: an automaton of thousands of edges takes minutes to write, and a
    caller with a time limit for the whole task (``ltl2pddl solve --timeout``) must not
    wait for it.

    Every argument is checked first (see ``_check_arguments``): a wrong one is refused by
    name rather than failing inside unified-planning, or being compiled into a task that
    answers another question.
    """
    init = _check_arguments(model, universe, init, automaton, name, start, costs)
    if deadline is not None:
        deadline = expect_float(deadline, "compile_product: deadline")
    built = build_export(model, universe, init, goal=None, name=name)
    domain_actions = list(built.problem.actions)
    q_init = automaton.step(automaton.initial, frozenset(init)) if start is None else start
    if isinstance(automaton, ConjunctionAutomaton):
        components: tuple[AutomatonLike, ...] = automaton.components
        starts = automaton.decode(q_init)
        tags = [str(i) for i in range(1, len(components) + 1)]
    else:
        components, starts, tags = (automaton,), (q_init,), [""]
    trackers = []
    for component, tag in zip(components, tags, strict=True):
        component_live = live_states(component)
        trackers.append((component, component_live,
                         _add_automaton_fluents(built, component_live, tag)))
    for action in domain_actions:
        for _, _, fluents in trackers:
            action.add_precondition(Not(fluents.pending()))
        action.add_effect(trackers[0][2].pending(), True)  # the first component syncs first
    for (component, component_live, fluents), q in zip(trackers, starts, strict=True):
        if q in component_live:
            built.problem.set_initial_value(fluents.states[q](), True)
            built.problem.set_initial_value(fluents.accepting(), q in component.accepting)
    syncs = 0
    for i, (component, component_live, fluents) in enumerate(trackers):
        after = trackers[i + 1][2] if i + 1 < len(trackers) else None
        syncs += _add_sync_actions(built, component, component_live, fluents, deadline, after)
    if costs is not None:
        _add_action_costs(built, model, universe, costs)
    built.problem.add_goal(And(*(f.accepting() for _, _, f in trackers),
                               *(Not(f.pending()) for _, _, f in trackers)))
    if len(trackers) == 1:
        note = (f"product with an automaton of {len(trackers[0][1])} live states: "
                f"sync-* actions track it after every domain action")
    else:
        sizes = ", ".join(str(len(live)) for _, live, _ in trackers)
        note = (f"product with {len(trackers)} automata run side by side, one per conjunct "
                f"of the instruction ({sizes} live states): after every domain action "
                f"sync1-* tracks the first, then sync2-* the second, and so on")
    built.pending_notes.append(("", note))
    return ProductProblem(finish_export(built), automaton, init, q_init,
                          live_states(automaton), syncs)


_AUTOMATON_MEMBERS = ("initial", "accepting", "edges", "step")


def _check_arguments(
    model: LearnedModel, universe: Universe, init: State, automaton: AutomatonLike,
    name: str, start: int | None, costs: Callable[[GroundAction], float] | None,
) -> State:
    """``init`` as a frozenset, once every argument of ``compile_product`` is what it must
    be. The atoms of ``init`` and of the automaton's guards go through ``check_atom``, so an
    atom of the wrong arity or over unknown objects is named with its declaration instead of
    failing in UP's expression checks. ``start`` must be a state of the automaton: any other
    number would compile a task whose automaton fluents are all false, which no plan solves."""
    where = "compile_product"
    expect_type(model, LearnedModel, f"{where}: model")
    expect_type(universe, Universe, f"{where}: universe")
    expect_type(init, (frozenset, set), f"{where}: init", "a frozenset of Atoms (a State)")
    for atom in init:
        _check_atom(atom, universe, f"{where}: init")
    if not isinstance(automaton, ConjunctionAutomaton) and not all(
            hasattr(automaton, member) for member in _AUTOMATON_MEMBERS):  # (edges: listed)
        raise ArgumentTypeError(f"{where}: automaton must be an Automaton (what "
                                f"ltl_to_automaton returns), got {kind_of(automaton)}")
    guard_atoms: set[Atom] = set()
    if isinstance(automaton, ConjunctionAutomaton):  # its own edges are never listed
        states: Set[int] | range = automaton.states
        for component in automaton.components:
            for _, component_guard, _ in component.edges:
                guard_atoms.update(atom for conjunction in component_guard
                                   for atom, _ in conjunction)
    else:
        states = set(getattr(automaton, "states", ())) | {automaton.initial}
        for src, guard, dst in automaton.edges:
            states.update((src, dst))
            for conjunction in guard:
                guard_atoms.update(atom for atom, _ in conjunction)
    for atom in guard_atoms:  # once each: a large automaton repeats its few atoms a lot
        _check_atom(atom, universe, f"{where}: automaton")
    expect_type(name, str, f"{where}: name")
    if start is not None:
        expect_type(start, int, f"{where}: start", "an int (a state of the automaton) or None")
        if start not in states:
            known = (f"0..{len(states) - 1}" if isinstance(states, range)
                     else ", ".join(map(str, sorted(states))))
            raise InputError(f"{where}: start {start} is not a state of the automaton; its "
                             f"states are {known}")
    if costs is not None and not callable(costs):
        raise ArgumentTypeError(f"{where}: costs must be a function from a GroundAction to "
                                f"its cost, or None; got {kind_of(costs)}")
    return frozenset(init)


def _check_atom(atom: Atom, universe: Universe, where: str) -> None:
    """One atom of the input against the universe, named with where it stood."""
    expect_type(atom, Atom, f"{where}: every atom", "an Atom")
    try:
        check_atom(atom, universe)
    except AtomError as error:
        raise type(error)(f"{where}: {atom}: {error}") from None


@dataclass(frozen=True)
class _AutomatonFluents:
    """The 0-ary fluents that track the automaton inside the domain."""

    pending: Any
    accepting: Any
    states: dict[int, Any]
    tag: str = ""
    """Which conjunct's automaton ("" when there is one automaton)."""


def _add_automaton_fluents(built: ExportBuilder, live: Set[int], tag: str = ""
                           ) -> _AutomatonFluents:
    """Declare ``sync-pending``, ``accepting`` and one ``aut-qN`` per live state, all false
    (with ``tag``, the automaton of one conjunct: ``sync-pending-2``, ``accepting-2``,
    ``aut2-qN``)."""
    problem = built.problem
    suffix = f"-{tag}" if tag else ""
    pending = Fluent(built.fresh_name(f"sync-pending{suffix}"), BoolType())
    accepting = Fluent(built.fresh_name(f"accepting{suffix}"), BoolType())
    problem.add_fluent(pending, default_initial_value=False)
    problem.add_fluent(accepting, default_initial_value=False)
    states = {}
    for q in sorted(live):
        states[q] = Fluent(built.fresh_name(f"aut{tag}-q{q}"), BoolType())
        problem.add_fluent(states[q], default_initial_value=False)
    return _AutomatonFluents(pending, accepting, states, tag)


class ProductTimeout(EngineError):
    """Compiling the product ran past the caller's deadline."""


def _add_sync_actions(
    built: ExportBuilder, automaton: AutomatonLike, live: Set[int],
    fluents: _AutomatonFluents, deadline: float | None = None,
    after: _AutomatonFluents | None = None,
) -> int:
    """One sync action per edge between live states and guard conjunction; returns how many.
    With ``after``, each hands on to that automaton's sync (the next conjunct's)."""
    syncs = 0
    edges = list(automaton.edges)
    for done, (src, guard, dst) in enumerate(edges):
        if deadline is not None and time.monotonic() > deadline:
            raise ProductTimeout(
                f"the time was up while compiling the product, after {done} of the "
                f"automaton's {len(edges)} edges ({len(live)} live states); an instruction "
                f"whose automaton is this large is better split into smaller ones")
        if src not in live or dst not in live:
            continue
        for k, conjunction in enumerate(guard):
            act = _sync_action(built, automaton, fluents, src, dst, k, conjunction, after)
            built.problem.add_action(act)
            built.bookkeeping.add(act.name)
            syncs += 1
    return syncs


def _sync_action(
    built: ExportBuilder,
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
    act = InstantaneousAction(built.fresh_name(f"sync{fluents.tag}-q{src}-q{dst}-{k}"))
    act.add_precondition(fluents.pending())
    act.add_precondition(fluents.states[src]())
    for atom, positive in conjunction:
        expr = built.ground(atom, f"automaton edge q{src}->q{dst}")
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


def _add_action_costs(built: ExportBuilder, model: LearnedModel, universe: Universe,
                      costs: Callable[[GroundAction], float]) -> None:
    problem = built.problem
    cost_fluents = {}
    for op in model.signature.operators:
        params = OrderedDict((f"x{i}", built.types[declared_type(t, built.types)])
                             for i, (_, t) in enumerate(op.parameters, 1))
        # Unbounded: a bound (>= 0, which _cost checks) would make the problem's kind
        # "bounded types", which the PDDL planners' UP classes refuse although PDDL has no
        # bounds to write, and UP's compilers then drop the action costs.
        fluent = Fluent(built.fresh_name(f"cost-{op.name}"), IntType(), params)
        problem.add_fluent(fluent, default_initial_value=0)
        cost_fluents[op.name] = fluent
        for grounding in universe.groundings(op):
            value = _cost(costs, grounding)
            problem.set_initial_value(
                fluent(*(built.objects[a] for a in grounding.args)), int(round(value)))
    metric: dict[Any, Any] = {}
    for action in problem.actions:
        exported = built.actions.get(action.name)
        if exported is None:  # a sync action of the automaton
            metric[action] = Int(0)
        else:
            metric[action] = cost_fluents[exported.operator](*action.parameters[:exported.arity])
    problem.add_quality_metric(MinimizeActionCosts(metric, default=Int(0)))


def _cost(costs: Callable[[GroundAction], float], action: GroundAction) -> float:
    """``costs(action)``, refused unless it is a finite number >= 0 (not a str, nor a bool:
    a critic that answers ``"1"`` or ``True`` is broken, and PDDL costs are numbers)."""
    value: object = costs(action)
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ArgumentTypeError(f"compile_product: costs({action}) must return a number, "
                                f"got {kind_of(value)} {value!r}")
    if not math.isfinite(value) or value < 0:
        raise InputError(f"compile_product: costs({action}) must be finite and >= 0, "
                         f"got {value!r}")
    return float(value)


