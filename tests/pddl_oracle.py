"""An independent oracle for "an LTL instruction on a PDDL problem": exhaustive search.

The compiler (LTL -> automaton -> PDDL product -> planner) is checked against this module,
so it shares none of the compiler's code: it reads the problem only through
unified-planning's own ``SequentialSimulator`` (UP's semantics of preconditions,
quantifiers, conditional effects and costs, not ours) and the instruction only through an
:class:`~ltl2pddl.ltl.automaton.Automaton`'s ``initial``/``accepting``/``step``. It searches
the explicit product of UP states and automaton states, so it is exact, and slow: meant for
the tests' small problems, with a state limit that fails loudly instead of hanging.

Word convention (the automaton module's): the automaton reads the label of the initial
state first, then the label of every successor; a plan is accepted when the state reached
after the last label is accepting. Labels hold only the atoms the automaton mentions, named
as UP names them: ``Atom(fluent_name, (object names, ...))``.
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

from unified_planning.exceptions import UPInvalidActionError
from unified_planning.model import FNode, InstantaneousAction, Problem, State
from unified_planning.model.fluent import get_all_fluent_exp
from unified_planning.model.metrics import MinimizeActionCosts, MinimizeSequentialPlanLength
from unified_planning.model.walkers import StateEvaluator
from unified_planning.plans import ActionInstance
from unified_planning.shortcuts import SequentialSimulator

from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl.automaton import Automaton

Cost = int | Fraction
Label = frozenset[Atom]
DEFAULT_MAX_STATES = 50_000  # product states; UP's simulator takes 5-20 ms per new UP state

__all__ = [
    "DEFAULT_MAX_STATES",
    "Cost",
    "Label",
    "OracleSolution",
    "PlanStep",
    "StateLimitExceeded",
    "changeable_atoms",
    "has_action_costs",
    "optimal_cost",
    "optimal_plan",
    "plan_cost",
    "trace_labels",
]


class StateLimitExceeded(RuntimeError):
    """The search met more states than allowed: no answer, rather than a wrong one or none."""


@dataclass(frozen=True)
class OracleSolution:
    """An optimal plan: ``cost`` is its total action cost, which is its length when the
    problem has no action costs (with costs, ``length`` is that of *one* cheapest plan, not
    the fewest actions)."""

    cost: Cost
    plan: tuple[ActionInstance, ...]

    @property
    def length(self) -> int:
        return len(self.plan)


# ------------------------------------------------------------------------ the problem


def has_action_costs(problem: Problem) -> bool:
    """Is the problem's metric "minimise the total action cost"?  Otherwise every action
    costs 1 (no metric, or "minimise the plan length")."""
    return any(isinstance(m, MinimizeActionCosts) for m in problem.quality_metrics)


def _cost_function(problem: Problem) -> Callable[[State, InstantaneousAction, tuple[FNode, ...]],
                                                 Cost]:
    """The cost of a ground action in the state it is applied in, as the problem's metric
    says; every other metric but plan length is refused, since "optimal" would mean
    something else."""
    metrics = list(problem.quality_metrics)
    if not metrics or all(isinstance(m, MinimizeSequentialPlanLength) for m in metrics):
        return lambda state, action, params: 1
    if len(metrics) != 1 or not isinstance(metrics[0], MinimizeActionCosts):
        raise ValueError(f"the oracle optimises plan length or action costs, not {metrics}")
    metric = metrics[0]
    evaluator = StateEvaluator(problem)
    env = problem.environment
    static = problem.get_static_fluents()
    known: dict[tuple[str, tuple[FNode, ...]], Cost] = {}  # costs that read no changing fluent

    def cost(state: State, action: InstantaneousAction, params: tuple[FNode, ...]) -> Cost:
        key = (action.name, params)
        if key in known:
            return known[key]
        expr = metric.get_action_cost(action)
        if expr is None:
            raise ValueError(f"action {action.name!r} has no cost in {metric}")
        binding = {env.expression_manager.ParameterExp(p): v
                   for p, v in zip(action.parameters, params, strict=True)}
        ground = expr.substitute(binding)
        number = Fraction(evaluator.evaluate(ground, state).constant_value())
        if number < 0:
            raise ValueError(f"{action.name}{params} costs {number}; uniform-cost search "
                             f"needs costs >= 0")
        value = int(number) if number.denominator == 1 else number
        if all(f.fluent() in static for f in env.free_vars_extractor.get(ground)):
            known[key] = value
        return value

    return cost


def _atom_expressions(problem: Problem, atoms: Iterable[Atom]) -> list[tuple[Atom, FNode]]:
    """Each atom as UP's ground fluent expression; a name UP does not know fails here,
    where the typo is visible, instead of silently never holding."""
    pairs = []
    for atom in sorted(set(atoms)):
        if not problem.has_fluent(atom.predicate):
            raise ValueError(f"{atom}: problem {problem.name!r} has no fluent "
                             f"{atom.predicate!r}")
        fluent = problem.fluent(atom.predicate)
        if not fluent.type.is_bool_type() or fluent.arity != len(atom.args):
            raise ValueError(f"{atom}: {fluent} is not a boolean fluent of arity "
                             f"{len(atom.args)}")
        for name in atom.args:
            if not problem.has_object(name):
                raise ValueError(f"{atom}: problem {problem.name!r} has no object {name!r}")
        pairs.append((atom, fluent(*(problem.object(name) for name in atom.args))))
    return pairs


def _label(state: State, atoms: Sequence[tuple[Atom, FNode]]) -> Label:
    return frozenset(atom for atom, fexp in atoms if state.get_value(fexp).is_true())


# ------------------------------------------------------------------ transitions, cached

Transition = tuple[ActionInstance, Cost, State]


class _Transitions:
    """The simulator's successors of a UP state, computed once per state: the product
    meets each UP state once per automaton state, and UP's simulator is the slow part.

    Every grounding of every action is tried with ``apply`` (``None``: not applicable)
    rather than listed by ``get_applicable_actions``, which evaluates each applicable
    action's effects once more, quantified ones expanded anew each time; groundings UP
    finds invalid (statically false preconditions) are dropped after the first try.
    """

    def __init__(self, problem: Problem) -> None:
        for action in problem.actions:
            if not isinstance(action, InstantaneousAction):
                raise ValueError(f"action {action.name!r} is a {type(action).__name__}; the "
                                 f"oracle simulates instantaneous actions only")
        self.simulator = SequentialSimulator(problem)
        self.cost = _cost_function(problem)
        em = problem.environment.expression_manager
        self._candidates = [
            (action, tuple(em.ObjectExp(o) for o in objects))
            for action in problem.actions
            if isinstance(action, InstantaneousAction)
            for objects in itertools.product(*(problem.objects(p.type)
                                               for p in action.parameters))
        ]
        self._cache: dict[State, list[Transition]] = {}

    def initial(self) -> State:
        return self.simulator.get_initial_state()

    def __call__(self, state: State) -> list[Transition]:
        found = self._cache.get(state)
        if found is None:
            found = []
            invalid = []
            for action, params in self._candidates:
                try:
                    successor = self.simulator.apply(state, action, params)
                except UPInvalidActionError:  # never applicable, e.g. move(home, home)
                    invalid.append((action, params))
                    continue
                if successor is not None:
                    found.append((ActionInstance(action, params),
                                  self.cost(state, action, params), successor))
            if invalid:
                self._candidates = [c for c in self._candidates if c not in invalid]
            self._cache[state] = found
        return found


# -------------------------------------------------------------------------- the oracle


def optimal_plan(problem: Problem, automaton: Automaton, keep_goal: bool = True,
                 max_states: int = DEFAULT_MAX_STATES) -> OracleSolution | None:
    """A cheapest plan whose trace the automaton accepts (and that ends in a goal state
    when ``keep_goal``), or ``None`` when there is none: the reachable product is then
    exhausted, which proves it. Raises :class:`StateLimitExceeded` after ``max_states``
    product states.

    Uniform-cost search (unit costs without a cost metric, where it is breadth-first),
    with the goal test when a node is taken from the queue, which is what makes the first
    accepted node a cheapest one.
    """
    labels = _atom_expressions(problem, automaton.atoms)
    moves = _Transitions(problem)
    s0 = moves.initial()
    start = (s0, automaton.step(automaton.initial, _label(s0, labels)))
    best: dict[tuple[State, int], Cost] = {start: 0}
    parent: dict[tuple[State, int], tuple[tuple[State, int], ActionInstance]] = {}
    tie = itertools.count()
    queue: list[tuple[Cost, int, tuple[State, int]]] = [(0, next(tie), start)]
    while queue:
        cost, _, node = heapq.heappop(queue)
        if cost > best[node]:
            continue  # a stale entry: the node was reached more cheaply since
        state, q = node
        if q in automaton.accepting and (not keep_goal or moves.simulator.is_goal(state)):
            return OracleSolution(cost, _path(parent, node))
        for action, step_cost, successor in moves(state):
            nxt = (successor, automaton.step(q, _label(successor, labels)))
            total = cost + step_cost
            if nxt not in best or total < best[nxt]:
                if nxt not in best and len(best) >= max_states:
                    raise StateLimitExceeded(f"more than {max_states} product states in "
                                             f"{problem.name!r}")
                best[nxt] = total
                parent[nxt] = (node, action)
                heapq.heappush(queue, (total, next(tie), nxt))
    return None


def optimal_cost(problem: Problem, automaton: Automaton, keep_goal: bool = True,
                 max_states: int = DEFAULT_MAX_STATES) -> Cost | None:
    """The optimal plan's cost (its length without action costs), or ``None``."""
    solution = optimal_plan(problem, automaton, keep_goal, max_states)
    return None if solution is None else solution.cost


def _path(parent: dict[tuple[State, int], tuple[tuple[State, int], ActionInstance]],
          node: tuple[State, int]) -> tuple[ActionInstance, ...]:
    actions = []
    while node in parent:
        node, action = parent[node]
        actions.append(action)
    return tuple(reversed(actions))


# -------------------------------------------------------------- replaying a plan


PlanStep: TypeAlias = ActionInstance | tuple[str, Sequence[str]]


def _resolve(problem: Problem, step: PlanStep) -> tuple[InstantaneousAction, tuple[FNode, ...]]:
    """A plan step as this problem's action and objects, looked up by name: a plan may come
    from a copy of the problem (a clone, a compiler's map-back, a file read again), or as
    ``("move", ("home", "shop"))``."""
    if isinstance(step, ActionInstance):
        name = step.action.name
        args = tuple(str(p.object().name) if p.is_object_exp() else str(p)
                     for p in step.actual_parameters)
    else:
        name, args = step[0], tuple(step[1])
    action = problem.action(name)
    if not isinstance(action, InstantaneousAction):
        raise ValueError(f"{name} is not an instantaneous action")
    em = problem.environment.expression_manager
    return action, tuple(em.ObjectExp(problem.object(arg)) for arg in args)


def _replay(problem: Problem, plan: Iterable[PlanStep]) -> Iterator[tuple[State, Cost]]:
    """The states of the plan's trace, each with the cost of the action that led there
    (0 for the initial state); an inapplicable action is an error, not a shorter trace."""
    moves = _Transitions(problem)
    state = moves.initial()
    yield state, 0
    for index, step in enumerate(plan):
        action, params = _resolve(problem, step)
        try:
            successor = moves.simulator.apply(state, action, params)
        except UPInvalidActionError:
            successor = None
        if successor is None:
            raise ValueError(f"step {index} of the plan, {step}, is not applicable")
        yield successor, moves.cost(state, action, params)
        state = successor


def trace_labels(problem: Problem, plan: Iterable[PlanStep],
                 atoms: Iterable[Atom]) -> list[Label]:
    """The labels (over ``atoms``) of the plan's trace, initial state first: what
    ``Automaton.accepts`` reads, to check a plan found by anything else."""
    pairs = _atom_expressions(problem, atoms)
    return [_label(state, pairs) for state, _ in _replay(problem, plan)]


def plan_cost(problem: Problem, plan: Iterable[PlanStep]) -> Cost:
    """The plan's cost under the problem's metric (its length without action costs)."""
    return sum((cost for _, cost in _replay(problem, plan)), start=0)


# ---------------------------------------------------------------- subgoal atoms


def _true_atoms(state: State, fluents: Sequence[tuple[Atom, FNode]]) -> frozenset[Atom]:
    return frozenset(atom for atom, fexp in fluents if state.get_value(fexp).is_true())


def changeable_atoms(problem: Problem, max_states: int = DEFAULT_MAX_STATES) -> list[Atom]:
    """The ground atoms that some reachable transition makes false, sorted.

    These are the subgoal atoms worth sampling instructions over: an atom that never
    becomes false once true (``Visited``-like, or static) cannot order anything, since
    ``F(a & F b)`` is then satisfied by reaching ``b`` and ``a`` in any order. Exact, by
    breadth-first search over every reachable UP state (so such an atom is also reachable:
    it is true just before); raises :class:`StateLimitExceeded` past ``max_states`` states.
    """
    static = problem.get_static_fluents()
    fluents = [
        (Atom(fexp.fluent().name, tuple(arg.object().name for arg in fexp.args)), fexp)
        for fluent in problem.fluents
        if fluent.type.is_bool_type() and fluent not in static
        for fexp in get_all_fluent_exp(problem, fluent)
    ]
    moves = _Transitions(problem)
    s0 = moves.initial()
    true_in = {s0: _true_atoms(s0, fluents)}
    queue = deque([s0])
    falls: set[Atom] = set()
    while queue:
        state = queue.popleft()
        for _, _, successor in moves(state):
            if successor not in true_in:
                if len(true_in) >= max_states:
                    raise StateLimitExceeded(f"more than {max_states} states in "
                                             f"{problem.name!r}")
                true_in[successor] = _true_atoms(successor, fluents)
                queue.append(successor)
            falls |= true_in[state] - true_in[successor]
    return sorted(falls)
