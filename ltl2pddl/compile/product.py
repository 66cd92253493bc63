"""The instruction's automaton compiled into a learned model's domain.

The model is exported as a UP problem (``ltl2pddl.io.pddl_writer``) and handed to the one
product compiler, ``ltl2pddl.compile.automaton.compile_automaton``, which a user's own PDDL
problems go through too; its docstring gives the encoding. What is particular to a learned
model lives here: checking the model, its universe and the automaton against each other,
and pricing each grounded operator (the skills' critic) as PDDL action costs.
"""

from __future__ import annotations

import math
import numbers
from collections import OrderedDict
from collections.abc import Callable, Set
from dataclasses import dataclass
from typing import Any

from unified_planning.model.metrics import MinimizeActionCosts
from unified_planning.shortcuts import (
    Fluent,
    Int,
    IntType,
)

from ltl2pddl.compile.automaton import ProductTimeout, compile_automaton
from ltl2pddl.core.invariants import without_implied
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction, State, Universe
from ltl2pddl.errors import (
    ArgumentTypeError,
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
from ltl2pddl.ltl.liveness import AutomatonLike
from ltl2pddl.ltl.progression import ProgressionAutomaton

__all__ = ["ProductProblem", "ProductTimeout", "compile_product"]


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
    # kept-for-safety conditions the model's own invariants imply from init (Room's
    # Visited(X) beside At(X)) change no plan, and would make every planner track them
    model = without_implied(model, init)
    if deadline is not None:
        deadline = expect_float(deadline, "compile_product: deadline")
    built = build_export(model, universe, init, goal=None, name=name)
    compiled = compile_automaton(built.problem, automaton, built.ground, start=start,
                                 deadline=deadline, in_place=True, fresh_name=built.fresh_name)
    built.bookkeeping.update(compiled.bookkeeping)
    if costs is not None:
        _add_action_costs(built, model, universe, costs)
    built.pending_notes.append(("", compiled.note))
    return ProductProblem(finish_export(built), automaton, init,
                          compiled.initial_automaton_state, compiled.live_states,
                          compiled.sync_actions)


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
    if not isinstance(automaton, ConjunctionAutomaton | ProgressionAutomaton) and not all(
            hasattr(automaton, member) for member in _AUTOMATON_MEMBERS):  # (edges: listed)
        raise ArgumentTypeError(f"{where}: automaton must be an Automaton (what "
                                f"ltl_to_automaton returns), got {kind_of(automaton)}")
    guard_atoms: set[Atom] = set()
    states: Set[int] | range
    if isinstance(automaton, ProgressionAutomaton):  # no edges: its formula's atoms
        states = automaton.states
        guard_atoms.update(automaton.atoms)
    elif isinstance(automaton, ConjunctionAutomaton):  # its own edges are never listed
        states = automaton.states
        for component in automaton.components:
            for _, component_guard, _ in component.edges:
                guard_atoms.update(atom for conjunction in component_guard
                                   for atom, _ in conjunction)
    else:
        listed = set(getattr(automaton, "states", ())) | {automaton.initial}
        for src, guard, dst in automaton.edges:
            listed.update((src, dst))
            for conjunction in guard:
                guard_atoms.update(atom for atom, _ in conjunction)
        states = listed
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


