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
from typing import Any

from unified_planning.model import Problem

from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl.samplers import Family, Task, sample_tasks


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
    of UP's applicability checks rather than one per grounding."""
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator

    problem = problem.clone()
    problem.clear_trajectory_constraints()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        simulator = UPSequentialSimulator(problem)
    rng = random.Random(f"subgoals-{seed}")
    candidates = _groundings(problem)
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
