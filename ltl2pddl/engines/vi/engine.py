"""``ltl2pddl-vi``: the value-iteration planner of ``ltl2pddl.engines.vi.mdp`` as a UP engine.

It exists so that the paper's planner can be run on exactly what every other engine gets:
plain UP problems, read from PDDL or built by ``product.compile_product``. The problem is
grounded (by templates, or UP's own grounder, folding static fluents as UP's other tools
do), every ground condition is compiled once into bit masks over the ground fluents, the
states are enumerated in order of their cost from the start, up to the optimum, into the
same flat table that ``vi.solve_mdp`` solves for the product MDP (``exhaustive``: every
reachable state, breadth first), and the greedy policy is read off as the plan.
Deterministic tables are solved by Bellman-Ford-style sweeps from infinity, so the plan is
optimal for the problem's action costs (or its length) and zero-cost actions are fine. Costs
may be numbers or static numeric functions (``compile_product``'s ``cost-Op(?x)``), which
UP's simplifier folds into numbers when grounding.

Limits are explicit rather than hoped for: ``state_limit`` (an engine parameter) caps the
explored states and yields MEMOUT with a message naming the limit, and the UP ``timeout`` is
checked while grounding, exploring and sweeping. Register it with :func:`register`; nothing
imports this module unless asked, so ``import ltl2pddl`` stays free of unified-planning.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import IO, Any

import unified_planning as up
from unified_planning.engines import (
    Credits,
    Engine,
    LogLevel,
    LogMessage,
    OptimalityGuarantee,
    PlanGenerationResult,
    PlanGenerationResultStatus,
)
from unified_planning.engines.compilers.grounder import GrounderHelper
from unified_planning.engines.mixins import OneshotPlannerMixin
from unified_planning.exceptions import UPUnsupportedProblemTypeError
from unified_planning.model import (
    FNode,
    InstantaneousAction,
    MinimizeActionCosts,
    MinimizeSequentialPlanLength,
    Problem,
    ProblemKind,
)
from unified_planning.model.problem_kind_versioning import LATEST_PROBLEM_KIND_VERSION
from unified_planning.model.types import domain_item, domain_size
from unified_planning.plans import ActionInstance, SequentialPlan

from ltl2pddl.engines.vi.ground import (
    Condition,
    GroundAction,
    GroundTask,
    all_of,
    any_of,
    conjunction,
    effect_masks,
    holds,
)
from ltl2pddl.engines.vi.lifted import Unsupported, ground_lifted
from ltl2pddl.engines.vi.mdp import (
    DeadlineReached,
    ExplicitMDP,
    IntArray,
    MDPBuilder,
    StateLimitReached,
    solve_mdp,
)
from ltl2pddl.errors import InputError

ENGINE_NAME = "ltl2pddl-vi"
_CHECK_EVERY = 256

_CREDITS = Credits(
    name=ENGINE_NAME,
    author="ltl2pddl",
    contact="the ltl2pddl maintainers",
    website="see the ltl2pddl README",
    license="MIT",
    short_description="Value iteration over the explicit state space (Xu & Fekri 2022).",
    long_description=(
        "Grounds the problem, enumerates the states cheaper than the optimum (or, exhaustive, "
        "every reachable state) up to a state limit and solves the Bellman equation over them "
        "exactly; optimal for plan length or action costs."
    ),
)


def register() -> None:
    """Add the engine to UP's factory, once, so ``OneshotPlanner(name="ltl2pddl-vi")`` works."""
    from unified_planning.shortcuts import get_environment

    factory = get_environment().factory
    if ENGINE_NAME not in factory.engines:
        factory.add_engine(ENGINE_NAME, "ltl2pddl.engines.vi.engine", "ValueIterationPlanner")


class _ConditionCompiler:
    """Turns grounded UP expressions into bit-mask tests; quantifiers are expanded over the
    problem's objects here, because UP's grounder leaves them in place."""

    def __init__(self, problem: Problem, helper: GrounderHelper) -> None:
        self.problem = problem
        self.env = problem.environment
        self.simplifier = helper.simplifier
        self.bits: dict[FNode, int] = {}

    def index(self, node: FNode) -> int:
        if node not in self.bits:
            if not node.fluent().type.is_bool_type():
                raise UPUnsupportedProblemTypeError(
                    f"{ENGINE_NAME} handles Boolean fluents only, not {node.fluent().name}")
            if any(not a.is_constant() for a in node.args):
                raise UPUnsupportedProblemTypeError(f"{node} is not ground after grounding")
            self.bits[node] = len(self.bits)
        return self.bits[node]

    def literals(self, node: FNode) -> tuple[int, int, list[Condition], bool]:
        """Split a conjunction into positive and negative fluent masks and the rest; the last
        item is False when the conjunction is trivially unsatisfiable."""
        positive = negative = 0
        rest: list[Condition] = []
        stack = [node]
        while stack:
            part = stack.pop()
            if part.is_and():
                stack.extend(part.args)
            elif part.is_fluent_exp():
                positive |= 1 << self.index(part)
            elif part.is_not() and part.arg(0).is_fluent_exp():
                negative |= 1 << self.index(part.arg(0))
            else:
                compiled = self.condition(part)
                if compiled is False:
                    return 0, 0, [], False
                if compiled is not True:
                    assert not isinstance(compiled, bool)
                    rest.append(compiled)
        return positive, negative, rest, not positive & negative

    def condition(self, node: FNode) -> Condition | bool:
        if node.is_bool_constant():
            return node.bool_constant_value()
        if node.is_fluent_exp():
            bit = 1 << self.index(node)
            return lambda s: bool(s & bit)
        if node.is_not():
            inner = self.condition(node.arg(0))
            if isinstance(inner, bool):
                return not inner
            return lambda s: not inner(s)
        if node.is_and():
            positive, negative, rest, possible = self.literals(node)
            if not possible:
                return False
            return conjunction(positive, negative, rest)
        if node.is_or():
            return any_of(self.condition(a) for a in node.args)
        if node.is_implies():
            em = self.env.expression_manager
            return self.condition(em.Or(em.Not(node.arg(0)), node.arg(1)))
        if node.is_iff():
            left, right = self.condition(node.arg(0)), self.condition(node.arg(1))
            return lambda s: holds(left, s) == holds(right, s)
        if node.is_exists() or node.is_forall():
            parts = [self.condition(body) for body in self._instances(node)]
            return any_of(parts) if node.is_exists() else all_of(parts)
        if node.is_equals():
            simplified = self.simplifier.simplify(node)
            if simplified.is_bool_constant():
                return simplified.bool_constant_value()
        raise UPUnsupportedProblemTypeError(f"{ENGINE_NAME} cannot evaluate {node}")

    def _instances(self, node: FNode) -> Iterator[FNode]:
        em = self.env.expression_manager
        variables = node.variables()
        domains = [[domain_item(self.problem, v.type, j)
                    for j in range(domain_size(self.problem, v.type))] for v in variables]
        for combo in itertools.product(*domains):
            subs: dict[Any, Any] = {em.VariableExp(v): o
                                    for v, o in zip(variables, combo, strict=True)}
            body = self.env.substituter.substitute(node.arg(0), subs)
            yield self.simplifier.simplify(body)


class _Grounder(GrounderHelper):
    """UP 1.3's grounder, minus a crash: when a parameter occurs in two static preconditions
    (miconic's ``(above ?f1 ?f2)`` with ``(origin ?p ?f)``...) its pruning removes an object
    twice and raises ValueError. Same pruning, each object removed once."""

    def _purge_items_list(self, items_list: list[list[FNode]], params: list[Any],
                          conds: list[FNode]) -> list[list[FNode]]:
        em = self._problem.environment.expression_manager
        pruned = []
        for param, objects in zip(params, items_list, strict=True):
            keep = list(objects)
            for cond in conds:
                positions = [i for i, a in enumerate(cond.args) if a == em.ParameterExp(param)]
                if positions:
                    valid = self._bool_static_fluent_valid_parameters(cond, positions[0])
                    keep = [o for o in keep if o in valid]
            pruned.append(keep)
        return pruned


def _ground(problem: Problem, deadline: float | None) -> GroundTask:
    """By templates (``lifted``), or with UP's grounder where they do not apply."""
    try:
        return ground_lifted(problem, deadline, reachable_only=True)
    except Unsupported:
        return _ground_with_up(problem, deadline)


def _ground_with_up(problem: Problem, deadline: float | None) -> GroundTask:
    helper = _Grounder(problem)
    compiler = _ConditionCompiler(problem, helper)
    initial = 0
    for fluent, value in problem.initial_values.items():
        if not fluent.fluent().type.is_bool_type():
            # Numbers may only price actions (compile_product's static ``cost-Op`` functions):
            # the simplifier folds them into constants, anything else is refused where used.
            continue
        bit = compiler.index(fluent)
        if value.is_true():
            initial |= 1 << bit
    em = problem.environment.expression_manager
    goal = compiler.condition(helper.simplifier.simplify(em.And(problem.goals)))
    cost_of = _cost_function(problem, helper)
    actions = []
    for k, (lifted, parameters, ground) in enumerate(helper.get_grounded_actions()):
        if deadline is not None and k % _CHECK_EVERY == 0 and time.monotonic() > deadline:
            raise DeadlineReached(f"the timeout passed while grounding ({k} groundings)", 0)
        if ground is None:
            continue  # UP's grounder proved it inapplicable or without effect
        if not isinstance(lifted, InstantaneousAction):
            raise UPUnsupportedProblemTypeError(f"{lifted.name} is not instantaneous")
        assert isinstance(ground, InstantaneousAction)
        compiled = _compile_action(compiler, em, lifted, tuple(parameters), ground,
                                   cost_of(lifted, tuple(parameters)))
        if compiled is not None:
            actions.append(compiled)
    return GroundTask(initial, goal, tuple(actions), len(compiler.bits))


def _compile_action(
    compiler: _ConditionCompiler,
    em: Any,
    lifted: InstantaneousAction,
    parameters: tuple[FNode, ...],
    ground: InstantaneousAction,
    cost: float,
) -> GroundAction | None:
    positive, negative, rest, possible = compiler.literals(em.And(ground.preconditions))
    if not possible:
        return None
    effects = []
    for effect in ground.effects:
        if effect.is_forall() or not effect.is_assignment():
            raise UPUnsupportedProblemTypeError(
                f"{ENGINE_NAME} supports Boolean assignments only, not {effect}")
        condition = compiler.condition(effect.condition) if effect.is_conditional() else True
        effects.append((condition, 1 << compiler.index(effect.fluent),
                        compiler.condition(effect.value)))
    add, delete, dynamic = effect_masks(effects)
    test = conjunction(0, 0, rest) if rest else None
    return GroundAction(lifted, parameters, positive, negative, test, add, delete, dynamic,
                        cost)


def _cost_function(
    problem: Problem, helper: GrounderHelper
) -> Callable[[InstantaneousAction, tuple[FNode, ...]], float]:
    """Unit costs for plan length (or no metric); for action costs, their ground values, with
    static functions folded in by the grounder's simplifier (which knows the initial state)."""
    metrics = problem.quality_metrics
    action_costs = [m for m in metrics if isinstance(m, MinimizeActionCosts)]
    other = [m for m in metrics
             if not isinstance(m, MinimizeActionCosts | MinimizeSequentialPlanLength)]
    if other or len(action_costs) > 1:
        raise UPUnsupportedProblemTypeError(f"{ENGINE_NAME} cannot optimise {metrics}")
    if not action_costs:
        return lambda action, parameters: 1.0
    metric = action_costs[0]
    env = problem.environment

    def cost(action: InstantaneousAction, parameters: tuple[FNode, ...]) -> float:
        expr = metric.get_action_cost(action)
        if expr is None:
            return 1.0
        expr = env.substituter.substitute(expr, dict(zip(action.parameters, parameters,
                                                         strict=True)))
        value = helper.simplifier.simplify(expr)
        if not (value.is_int_constant() or value.is_real_constant()):
            raise UPUnsupportedProblemTypeError(
                f"the cost of {action.name}{parameters} is not a constant: {value}")
        number = float(value.constant_value())
        if number < 0:
            raise UPUnsupportedProblemTypeError(f"negative cost {number} for {action.name}")
        return number

    return cost


class _SuccessorGenerator:
    """Finds the applicable ground actions of a state without testing all of them.

    Each action is filed under one fluent of its positive precondition, the one observed true
    least often in the states explored so far, and only the buckets of fluents true in the
    state are tested. The first states are scanned in full, to learn those frequencies.
    """

    def __init__(self, actions: tuple[GroundAction, ...], warmup: int = 64) -> None:
        self.actions = actions
        self.warmup = warmup
        self.warming = True
        self.seen: list[int] = []
        self.always: tuple[GroundAction, ...] = actions
        self.buckets: dict[int, tuple[GroundAction, ...]] = {}
        self.triggers = 0

    def __call__(self, state: int) -> Iterator[GroundAction]:
        if self.warming:
            self.seen.append(state)
            if len(self.seen) >= self.warmup:
                self._file()
                self.warming, self.seen = False, []
        for action in self.always:
            if action.applicable(state):
                yield action
        present = state & self.triggers
        while present:
            low = present & -present
            present ^= low
            for action in self.buckets[low]:
                if action.applicable(state):
                    yield action

    def _file(self) -> None:
        counts: dict[int, int] = {}
        for state in self.seen:
            while state:
                low = state & -state
                state ^= low
                counts[low] = counts.get(low, 0) + 1
        always: list[GroundAction] = []
        buckets: dict[int, list[GroundAction]] = {}
        for action in self.actions:
            bits = action.positive
            if not bits:
                always.append(action)
                continue
            best, best_count = 0, -1
            while bits:
                low = bits & -bits
                bits ^= low
                count = counts.get(low, 0)
                if best_count < 0 or count < best_count:
                    best, best_count = low, count
            buckets.setdefault(best, []).append(action)
        self.always = tuple(always)
        self.buckets = {bit: tuple(group) for bit, group in buckets.items()}
        self.triggers = sum(self.buckets)


@dataclass(frozen=True)
class _Search:
    status: PlanGenerationResultStatus
    plan: SequentialPlan | None
    message: str
    expanded: int
    cost: float
    rate: float | None = None
    """States explored per second."""


def _search(
    problem: Problem, state_limit: int, epsilon: float, max_iterations: int,
    deadline: float | None, exhaustive: bool = False,
) -> _Search:
    task = _ground(problem, deadline).relevant().possible()
    started = time.monotonic()
    mdp, complete = (_explore(task, state_limit, deadline), True) if exhaustive else \
        _explore_focused(task, state_limit, deadline)
    explored = mdp.n_states
    seconds = time.monotonic() - started
    per_second = explored / max(seconds, 1e-6)
    rate = f", explored in {seconds:.2f} s ({per_second:,.0f} states/s)"
    space = (f"{explored} reachable states" if complete else
             f"{explored} states, those cheaper than the optimum and their successors")
    solution = solve_mdp(mdp, epsilon=epsilon, max_iterations=max_iterations, deadline=deadline)
    if solution.timed_out:
        raise DeadlineReached(f"the timeout passed during value iteration over {explored} "
                              "states", explored)
    if solution.success[0] <= 0:
        return _Search(PlanGenerationResultStatus.UNSOLVABLE_PROVEN, None,
                       f"none of the {explored} reachable states satisfies the goal",
                       explored, float("inf"))
    steps = _greedy_plan(mdp, solution.policy)
    status = (PlanGenerationResultStatus.SOLVED_OPTIMALLY if solution.converged
              else PlanGenerationResultStatus.SOLVED_SATISFICING)
    cost = float(solution.value[0])
    return _Search(status, SequentialPlan(steps), f"plan of {len(steps)} actions, cost {cost:g}, "
                   f"over {space}, with {task.fluents} ground fluents{rate}",
                   explored, cost, per_second)


def _explore(
    task: GroundTask, state_limit: int, deadline: float | None
) -> ExplicitMDP[GroundAction]:
    """Every state reachable from the initial one, breadth first, as a deterministic table;
    goal states are not expanded, since the plan ends there. The paper's Algorithm 1 as
    written (``exhaustive=True``): its table gives every reachable state's value."""
    builder: MDPBuilder[GroundAction] = MDPBuilder()
    index = {task.initial: builder.add_state(holds(task.goal, task.initial))}
    states = [task.initial]
    applicable = _SuccessorGenerator(task.actions)
    i = 0
    while i < len(states):
        if deadline is not None and i % _CHECK_EVERY == 0 and time.monotonic() > deadline:
            raise DeadlineReached(f"the timeout passed after exploring {i} states", i)
        state = states[i]
        if not holds(task.goal, state):
            for action in applicable(state):
                nxt = action.apply(state)
                if nxt == state:
                    continue  # a self-loop never shortens a plan
                j = index.get(nxt, -1)
                if j < 0:
                    if len(states) >= state_limit:
                        raise StateLimitReached(_limit_message(state_limit, i), i)
                    j = builder.add_state(holds(task.goal, nxt))
                    index[nxt] = j
                    states.append(nxt)
                builder.add_choice(i, action.cost, action, [(j, 1.0)])
        i += 1
    return builder.build()


def _explore_focused(
    task: GroundTask, state_limit: int, deadline: float | None
) -> tuple[ExplicitMDP[GroundAction], bool]:
    """The states a plan at most as costly as the optimum can pass through, in order of
    their cost from the start (uniform-cost search), as a deterministic table; the flag
    says whether that was every reachable state (no goal was reachable).

    Value iteration needs no more to be exact at the start: every state of an optimal plan
    is cheaper than the optimum C*, so it is expanded before the first goal is taken off
    the queue at C*, and the states left out only remove options costing at least C*. The
    successors found but not expanded stay in the table without choices (dead ends there),
    so value iteration over it gives the start state's optimal value and its plan. On the
    planner benchmark this is tens of thousands of states where the reachable product has
    millions (8 blocks and more)."""
    index = {task.initial: 0}
    states = [task.initial]
    goal = [holds(task.goal, task.initial)]
    best = [0.0]
    choices: dict[int, list[tuple[float, GroundAction, int]]] = {}
    queue = [(0.0, 0)]
    applicable = _SuccessorGenerator(task.actions)
    complete = True
    while queue:
        cost, i = heapq.heappop(queue)
        if cost > best[i] or i in choices:
            continue  # a stale entry: the state was reached more cheaply since
        if goal[i]:
            complete = False
            break
        if deadline is not None and len(choices) % _CHECK_EVERY == 0 \
                and time.monotonic() > deadline:
            raise DeadlineReached(f"the timeout passed after exploring {len(choices)} states",
                                  len(choices))
        state = states[i]
        out = choices[i] = []
        for action in applicable(state):
            nxt = action.apply(state)
            if nxt == state:
                continue  # a self-loop never shortens a plan
            j = index.get(nxt, -1)
            if j < 0:
                if len(states) >= state_limit:
                    raise StateLimitReached(_limit_message(state_limit, len(choices)),
                                            len(choices))
                j = index[nxt] = len(states)
                states.append(nxt)
                goal.append(holds(task.goal, nxt))
                best.append(math.inf)
            out.append((action.cost, action, j))
            if cost + action.cost < best[j]:
                best[j] = cost + action.cost
                heapq.heappush(queue, (best[j], j))
    builder: MDPBuilder[GroundAction] = MDPBuilder()
    for flag in goal:
        builder.add_state(flag)
    for i in sorted(choices):
        for cost, action, j in choices[i]:
            builder.add_choice(i, cost, action, [(j, 1.0)])
    return builder.build(), complete


def _limit_message(state_limit: int, expanded: int) -> str:
    return (f"more than state_limit={state_limit} states are reachable "
            f"(stopped after exploring {expanded}); raise it with "
            f"OneshotPlanner(name={ENGINE_NAME!r}, params={{'state_limit': ...}})")


def _greedy_plan(mdp: ExplicitMDP[GroundAction], policy: IntArray) -> list[ActionInstance]:
    """The policy's actions from the initial state to a goal; the table is deterministic, so
    each choice's only successor is the next state."""
    steps = []
    x = 0
    while not mdp.goal[x]:
        c = int(policy[x])
        if c < 0:
            raise AssertionError(f"no policy in reachable state {x}; the solver is broken")
        steps.append(mdp.choice_label[c].instance())
        x = int(mdp.entry_dst[mdp.entry_start[c]])
        if len(steps) > mdp.n_states:
            raise AssertionError("the greedy policy loops; the solver is broken")
    return steps


class ValueIterationPlanner(Engine, OneshotPlannerMixin):
    """Explicit-state value iteration; params: ``state_limit``, ``epsilon``, ``max_iterations``
    and ``exhaustive`` (every reachable state, as the paper's Algorithm 1 is written, rather
    than the states an optimal plan can pass through: same plan cost, far more states).
    """

    def __init__(self, state_limit: int = 2_000_000, epsilon: float = 1e-9,
                 max_iterations: int = 100_000, exhaustive: bool = False) -> None:
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        if state_limit < 1:
            raise InputError(f"state_limit must be at least 1, got {state_limit}")
        self.state_limit = int(state_limit)
        self.epsilon = float(epsilon)
        self.max_iterations = int(max_iterations)
        if not isinstance(exhaustive, bool):
            raise InputError(f"exhaustive must be true or false, got {exhaustive!r}")
        self.exhaustive = exhaustive

    @property
    def name(self) -> str:
        return ENGINE_NAME

    @staticmethod
    def supported_kind() -> ProblemKind:
        kind = ProblemKind(version=LATEST_PROBLEM_KIND_VERSION)
        kind.set_problem_class("ACTION_BASED")
        kind.set_typing("FLAT_TYPING")
        kind.set_typing("HIERARCHICAL_TYPING")
        for feature in ("NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS", "EQUALITIES",
                        "EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS"):
            kind.set_conditions_kind(feature)
        for feature in ("CONDITIONAL_EFFECTS", "STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS",
                        "FLUENTS_IN_BOOLEAN_ASSIGNMENTS"):
            kind.set_effects_kind(feature)
        kind.set_quality_metrics("ACTIONS_COST")
        kind.set_quality_metrics("PLAN_LENGTH")
        kind.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
        kind.set_actions_cost_kind("REAL_NUMBERS_IN_ACTIONS_COST")
        kind.set_actions_cost_kind("STATIC_FLUENTS_IN_ACTIONS_COST")
        kind.set_numbers("BOUNDED_TYPES")  # cost functions of problems from other sources
        return kind

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return problem_kind <= ValueIterationPlanner.supported_kind()

    @staticmethod
    def satisfies(optimality_guarantee: OptimalityGuarantee) -> bool:
        return optimality_guarantee in (OptimalityGuarantee.SATISFICING,
                                        OptimalityGuarantee.SOLVED_OPTIMALLY)

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits | None:
        return _CREDITS

    def _solve(
        self,
        problem: up.model.AbstractProblem,
        heuristic: Callable[[Any], float | None] | None = None,
        timeout: float | None = None,
        output_stream: IO[str] | None = None,
    ) -> PlanGenerationResult:
        if not isinstance(problem, Problem):
            raise UPUnsupportedProblemTypeError(f"{ENGINE_NAME} solves classical Problems only")
        if heuristic is not None:
            warnings.warn(f"{ENGINE_NAME} explores states in order of their cost from the "
                          "start; the heuristic is ignored", UserWarning, stacklevel=2)
        started = time.monotonic()
        deadline = None if timeout is None else started + timeout
        try:
            found = _search(problem, self.state_limit, self.epsilon, self.max_iterations,
                            deadline, self.exhaustive)
        except StateLimitReached as exc:
            return self._result(PlanGenerationResultStatus.MEMOUT, None, str(exc), started,
                                exc.expanded, LogLevel.ERROR, output_stream)
        except DeadlineReached as exc:
            return self._result(PlanGenerationResultStatus.TIMEOUT, None, str(exc), started,
                                exc.expanded, LogLevel.INFO, output_stream)
        return self._result(found.status, found.plan, found.message, started, found.expanded,
                            LogLevel.INFO, output_stream, cost=found.cost, rate=found.rate)

    def _result(
        self,
        status: PlanGenerationResultStatus,
        plan: SequentialPlan | None,
        message: str,
        started: float,
        expanded: int,
        level: LogLevel,
        output_stream: IO[str] | None,
        cost: float | None = None,
        rate: float | None = None,
    ) -> PlanGenerationResult:
        seconds = time.monotonic() - started
        if output_stream is not None:
            output_stream.write(f"{ENGINE_NAME}: {message} ({seconds:.3f} s)\n")
        metrics = {"engine_internal_time": f"{seconds:.6f}", "expanded_states": str(expanded)}
        if cost is not None:
            metrics["plan_cost"] = f"{cost:g}"
        if rate is not None:
            metrics["states_per_second"] = f"{rate:.0f}"
        return PlanGenerationResult(status, plan, self.name, metrics=metrics,
                                    log_messages=[LogMessage(level, message)])
