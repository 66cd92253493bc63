"""Instructions sampled for a PDDL problem: the paper's families over atoms that can become false.

An atom that no action ever deletes orders nothing (once true, it stays true, so
``F(a & F b)`` is also met by ``b`` first), so subgoals are ground atoms of fluents that some
action can make false (a conditional effect counts) and that random walks from the initial
state see true: reachable, and so mostly solvable tasks, without a planner to find them.
"""

from __future__ import annotations

import itertools
import random
import warnings
from typing import TYPE_CHECKING, Any

from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl.samplers import Family, Task, sample_tasks

if TYPE_CHECKING:  # unified-planning is imported by the functions that use it
    from unified_planning.model import Problem


def deletable_fluents(problem: Problem) -> frozenset[str]:
    """Names of the fluents some action's effect (conditional ones too) can set false."""
    names = set()
    for action in problem.actions:
        for effect in getattr(action, "effects", ()):
            value = effect.value
            # an assignment of an expression (not a constant) may falsify too
            if not value.is_bool_constant() or not value.bool_constant_value():
                names.add(effect.fluent.fluent().name)
    return frozenset(names)


def subgoal_atoms(problem: Problem, seed: int = 0, walks: int = 20,
                  steps: int = 30) -> list[Atom]:
    """Atoms of deletable fluents that some random walk of the problem makes true, sorted.

    Each step takes the first applicable grounding in a random order, so a step costs a few
    of UP's applicability checks rather than one per grounding. Above ``WALK_GROUNDINGS``
    type-correct groundings (an untyped IPC domain has 13^4 on depot p01), the walks take
    only those whose static preconditions hold initially: the others never apply, so the
    walks are the same random walks, only cheaper."""
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator

    problem = problem.clone()
    problem.clear_trajectory_constraints()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        simulator = UPSequentialSimulator(problem)
    rng = random.Random(f"subgoals-{seed}")
    candidates = _groundings(problem)
    if len(candidates) > WALK_GROUNDINGS:
        candidates = _statically_possible(problem)
    watched = _expressions(problem, deletable_fluents(problem))
    seen: set[Atom] = set()
    for _ in range(walks):
        state = simulator.get_initial_state()
        for _ in range(steps):
            seen.update(atom for atom, expr in watched
                        if state.get_value(expr).bool_constant_value())
            successor = _random_successor(simulator, state, candidates, rng)
            if successor is None:
                break
            state = successor
        seen.update(atom for atom, expr in watched if state.get_value(expr).bool_constant_value())
    return sorted(seen)


WALK_GROUNDINGS = 5000
"""Groundings beyond which ``subgoal_atoms`` leaves out the statically impossible ones
first (each costs UP's simulator milliseconds to refuse)."""


def _expressions(problem: Problem, fluents: frozenset[str]) -> list[tuple[Atom, Any]]:
    """Every ground atom of ``fluents``, with its UP expression."""
    from unified_planning.model.fluent import get_all_fluent_exp

    return [(Atom(fluent.name, tuple(a.object().name for a in expression.args)), expression)
            for fluent in problem.fluents
            if fluent.name in fluents and fluent.type.is_bool_type()
            for expression in get_all_fluent_exp(problem, fluent)]


def _groundings(problem: Problem) -> list[tuple[Any, tuple[Any, ...]]]:
    """Every action with every type-correct tuple of objects (UP 1.3's own grounder fails on
    some domains' static preconditions, e.g. a lift's ``above``)."""
    em = problem.environment.expression_manager
    return [(action, tuple(em.ObjectExp(o) for o in objects))
            for action in problem.actions
            for objects in itertools.product(*(problem.objects(p.type)
                                               for p in action.parameters))]


def _random_successor(simulator: Any, state: Any,
                      candidates: list[tuple[Any, tuple[Any, ...]]],
                      rng: random.Random) -> Any:
    """The successor by a random applicable grounding, or None when none applies."""
    from unified_planning.exceptions import UPInvalidActionError

    for index in rng.sample(range(len(candidates)), len(candidates)):
        action, params = candidates[index]
        try:
            successor = simulator.apply(state, action, params)
        except UPInvalidActionError:  # a grounding UP finds invalid, e.g. move(a, a)
            continue
        if successor is not None:
            return successor
    return None


def sample_pddl_tasks(problem: Problem, family: Family, n: int, seed: int = 0,
                      atoms: list[Atom] | None = None) -> list[Task]:
    """``n`` instructions of ``family`` over ``subgoal_atoms(problem)`` (or ``atoms``)."""
    pool = atoms if atoms is not None else subgoal_atoms(problem, seed)
    return sample_tasks(family, pool, n, seed)


def _statically_possible(problem: Problem) -> list[tuple[Any, tuple[Any, ...]]]:
    """Every grounding (action, object expressions) whose positive preconditions over
    static fluents (no effect changes them) hold initially: the others never apply."""
    changed = {e.fluent.fluent().name for a in problem.actions
               for e in getattr(a, "effects", ())}
    static = {f.name for f in problem.fluents} - changed
    initial = initial_atoms(problem)
    em = problem.environment.expression_manager
    out = []
    for action in problem.actions:
        tests = _static_tests(action, static)
        for objects in itertools.product(*(problem.objects(p.type)
                                           for p in action.parameters)):
            names = [o.name for o in objects]
            if all(Atom(name, tuple(names[a] if isinstance(a, int) else a for a in args))
                   in initial for name, args in tests):
                out.append((action, tuple(em.ObjectExp(o) for o in objects)))
    return out


def _static_tests(action: Any, static: set[str]) -> list[tuple[str, tuple[int | str, ...]]]:
    """The action's positive static preconditions: (fluent, each argument as the index of
    a parameter or an object's name)."""
    parameters = [p.name for p in action.parameters]
    conjuncts = list(action.preconditions)
    tests = []
    while conjuncts:
        node = conjuncts.pop()
        if node.is_and():
            conjuncts += node.args
        elif node.is_fluent_exp() and node.fluent().name in static:
            args: list[int | str] = []
            for arg in node.args:
                if arg.is_parameter_exp():
                    args.append(parameters.index(arg.parameter().name))
                elif arg.is_object_exp():
                    args.append(arg.object().name)
                else:
                    break
            else:
                tests.append((node.fluent().name, tuple(args)))
    return tests


def initial_atoms(problem: Problem) -> set[Atom]:
    """The Boolean atoms true initially (the reader's ``initial_state_from_up`` refuses the
    numeric fluents of a domain with action costs)."""
    return {Atom(fluent.fluent().name, tuple(a.object().name for a in fluent.args))
            for fluent, value in problem.explicit_initial_values.items()
            if value.is_bool_constant() and value.bool_constant_value()}
