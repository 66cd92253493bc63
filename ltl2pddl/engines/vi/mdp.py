"""Value iteration over the product MDP of a learned model and an automaton (Xu & Fekri 2022,
Algorithm 1).

The classical compilation (``product.compile_product``) keeps only each rule's most likely
outcome, so a planner there cannot tell a safe route from a risky one. Here the model's full
distribution Φ(s' | s, a) is kept, including the chance that nothing changes, and the Bellman
equation is solved on the product of that MDP with the instruction's automaton:

    Q(x, a) = c(a) + Σ_x' p(x' | x, a) V(x'),   V(x) = min_a Q(x, a),   V(accepting) = 0

Product states are ``(q, s)`` pairs reachable from the start under the word convention of
``ltl2pddl.ltl.automaton`` (the automaton reads L(s0), then the label of every successor), so
for a deterministic model the greedy plan is as long as ``explicit.shortest_plan``'s.

Plain value iteration is only correct where the task can be finished with probability one, and
it never converges on states that can fail: started at 0 their values creep up forever, started
at infinity the states whose actions can *fail and retry* (self-loops) never leave infinity. So
the table is first analysed as a graph (which states can accept at all, which can accept almost
surely), the probability of acceptance is maximised where it is below one, and the expected
cost is then minimised among the actions that keep that probability. Everything works on flat
numpy arrays built once, so a sweep costs a few vector operations whatever the state count.
The same solver runs the ``ltl2pddl-vi`` unified-planning engine (``ltl2pddl.engines.vi.engine``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence, Set
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np
import numpy.typing as npt

from ltl2pddl.core.invariants import without_implied
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction, State, Universe
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.errors import InputError, Ltl2pddlError
from ltl2pddl.ltl.liveness import AutomatonLike, live_states

ProductState = tuple[int, State]
CostFunction = Callable[[GroundAction], float]
IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

A = TypeVar("A")

_TOLERANCE = 1e-9
_DEADLINE_CHECK_EVERY = 256


class StateLimitReached(Ltl2pddlError):
    """Raised inside builders when the reachable space outgrows its budget; callers turn it
    into the TOO_LARGE status, never let it escape."""

    def __init__(self, message: str, expanded: int) -> None:
        super().__init__(message)
        self.expanded = expanded


class DeadlineReached(Ltl2pddlError):
    """Raised inside builders at the deadline; callers turn it into the TIMEOUT status."""

    def __init__(self, message: str, expanded: int) -> None:
        super().__init__(message)
        self.expanded = expanded


# --------------------------------------------------------------------------- explicit MDPs


@dataclass(frozen=True)
class ExplicitMDP(Generic[A]):
    """A finite MDP as flat arrays (CSR-like), so a Bellman sweep is a handful of numpy calls.

    State ``i`` owns choices ``choice_start[i]:choice_start[i+1]``; choice ``c`` owns the
    successor entries ``entry_start[c]:entry_start[c+1]``. ``choice_label[c]`` is whatever the
    caller needs to turn a choice back into an action. Goal states own no choices; other states
    without choices are dead ends.
    """

    goal: BoolArray
    choice_start: IntArray
    choice_cost: FloatArray
    choice_label: Sequence[A]
    entry_start: IntArray
    entry_dst: IntArray
    entry_prob: FloatArray
    choice_state: IntArray = field(init=False, repr=False, compare=False)
    entry_choice: IntArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n, m = self.n_states, self.n_choices
        object.__setattr__(
            self, "choice_state", np.repeat(np.arange(n), np.diff(self.choice_start))
        )
        object.__setattr__(
            self, "entry_choice", np.repeat(np.arange(m), np.diff(self.entry_start))
        )

    @property
    def n_states(self) -> int:
        return len(self.goal)

    @property
    def n_choices(self) -> int:
        return len(self.choice_cost)

    @property
    def deterministic(self) -> bool:
        """Every choice has one successor: exact Bellman-Ford from infinity then applies."""
        return bool(np.all(np.diff(self.entry_start) == 1))

    def successors(self, choice: int) -> list[tuple[int, float]]:
        lo, hi = int(self.entry_start[choice]), int(self.entry_start[choice + 1])
        return [(int(d), float(p)) for d, p in
                zip(self.entry_dst[lo:hi], self.entry_prob[lo:hi], strict=True)]


class MDPBuilder(Generic[A]):
    """Accumulates states and choices in discovery order, which must also be expansion order
    (breadth first), so that each state's choices are contiguous without sorting."""

    def __init__(self) -> None:
        self._goal: list[bool] = []
        self._owner: list[int] = []
        self._cost: list[float] = []
        self._label: list[A] = []
        self._entry_start: list[int] = [0]
        self._dst: list[int] = []
        self._prob: list[float] = []

    def add_state(self, goal: bool) -> int:
        self._goal.append(goal)
        return len(self._goal) - 1

    @property
    def n_states(self) -> int:
        return len(self._goal)

    def add_choice(
        self, state: int, cost: float, label: A, successors: Sequence[tuple[int, float]]
    ) -> None:
        if self._owner and state < self._owner[-1]:
            raise InputError("choices must be added state by state, in state order")
        if not math.isfinite(cost) or cost < 0:
            raise InputError(f"action costs must be finite and non-negative, got {cost} "
                             f"for {label}")
        self._owner.append(state)
        self._cost.append(float(cost))
        self._label.append(label)
        for dst, p in successors:
            self._dst.append(dst)
            self._prob.append(p)
        self._entry_start.append(len(self._dst))

    def build(self) -> ExplicitMDP[A]:
        n = len(self._goal)
        owners = np.asarray(self._owner, dtype=np.int64)
        counts = np.bincount(owners, minlength=n) if n else np.zeros(0, dtype=np.int64)
        choice_start = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=choice_start[1:])
        return ExplicitMDP(
            goal=np.asarray(self._goal, dtype=np.bool_),
            choice_start=choice_start,
            choice_cost=np.asarray(self._cost, dtype=np.float64),
            choice_label=tuple(self._label),
            entry_start=np.asarray(self._entry_start, dtype=np.int64),
            entry_dst=np.asarray(self._dst, dtype=np.int64),
            entry_prob=np.asarray(self._prob, dtype=np.float64),
        )


@dataclass(frozen=True)
class MDPSolution:
    """Per-state results of ``solve_mdp``; ``policy[i]`` is a choice index or -1.

    ``value`` is the expected cost until the run is absorbed (acceptance, or a state from which
    acceptance is impossible); where ``success`` is 1 that is the expected cost to acceptance,
    the paper's V. It is infinite where acceptance is impossible.
    """

    value: FloatArray
    success: FloatArray
    policy: IntArray
    sweeps: int
    converged: bool
    timed_out: bool


def solve_mdp(
    mdp: ExplicitMDP[A],
    *,
    epsilon: float = 1e-9,
    max_iterations: int = 10_000,
    deadline: float | None = None,
) -> MDPSolution:
    """Maximise the probability of reaching a goal, then minimise the expected cost among the
    choices that keep it; see the module docstring for why both are needed."""
    deterministic = mdp.deterministic
    can_reach = _reach(mdp, mdp.goal, np.ones(mdp.n_choices, dtype=np.bool_))
    sure, success, k1, ok1, late1 = _success_probability(mdp, can_reach, deterministic, epsilon,
                                                         max_iterations, deadline)
    allowed, absorbing, proper = _cost_criterion(mdp, can_reach, sure, success, deterministic,
                                                 epsilon)
    value, k2, ok2, late2 = _min_cost(mdp, allowed, absorbing, proper, deterministic, epsilon,
                                      max_iterations, deadline)
    policy = _greedy_policy(mdp, value, allowed, proper, can_reach, deterministic)
    value[~can_reach] = math.inf  # failure was free inside the sweeps; it is not an answer
    return MDPSolution(value, success, policy, k1 + k2, ok1 and ok2, late1 or late2)


def _success_probability(
    mdp: ExplicitMDP[A],
    can_reach: BoolArray,
    deterministic: bool,
    epsilon: float,
    max_iterations: int,
    deadline: float | None,
) -> tuple[BoolArray, FloatArray, int, bool, bool]:
    """The states that accept almost surely and each state's best probability of acceptance,
    with the sweeps that took; a deterministic table needs no sweeps (reachable is sure)."""
    if deterministic:
        return can_reach, can_reach.astype(np.float64), 0, True, False
    sure = _almost_sure(mdp, mdp.goal, np.ones(mdp.n_choices, dtype=np.bool_))
    success, sweeps, converged, late = _max_probability(mdp, can_reach, sure, epsilon,
                                                        max_iterations, deadline)
    return sure, success, sweeps, converged, late


def _cost_criterion(
    mdp: ExplicitMDP[A],
    can_reach: BoolArray,
    sure: BoolArray,
    success: FloatArray,
    deterministic: bool,
    epsilon: float,
) -> tuple[BoolArray, BoolArray, BoolArray]:
    """Which choices the cost criterion may use (those keeping the best probability), which
    states absorb the run, and which are absorbed almost surely (``proper``)."""
    if deterministic:
        allowed = can_reach[mdp.entry_dst]  # one entry per choice, in choice order
        return allowed, mdp.goal.copy(), can_reach
    owner = mdp.choice_state
    outside_sure = np.bincount(mdp.entry_choice, weights=~sure[mdp.entry_dst],
                               minlength=mdp.n_choices) > 0
    q_success = _choice_sums(mdp, success)
    keeps = q_success >= success[owner] - max(_TOLERANCE, 10 * epsilon)
    allowed = np.where(sure[owner], ~outside_sure, keeps)
    absorbing = mdp.goal | ~can_reach
    proper = _almost_sure(mdp, absorbing | sure, allowed) & can_reach
    if np.any((mdp.choice_cost <= 0) & allowed):
        raise InputError("a stochastic model needs positive action costs: value iteration "
                         "from zero cannot rule out zero-cost loops")
    return allowed, absorbing, proper


def _greedy_policy(
    mdp: ExplicitMDP[A],
    value: FloatArray,
    allowed: BoolArray,
    proper: BoolArray,
    can_reach: BoolArray,
    deterministic: bool,
) -> IntArray:
    """One cost-optimal allowed choice per state (-1 at goals and where acceptance is
    impossible); ties go to the first choice, or in a deterministic table the fewest steps."""
    owner = mdp.choice_state
    q = mdp.choice_cost + _choice_sums(mdp, value)
    q[~allowed] = math.inf
    best = _segment_reduce(mdp, q, math.inf, use_max=False)
    scale = np.maximum(1.0, np.abs(np.where(np.isfinite(best), best, 0.0)))
    candidate = allowed & (q <= best[owner] + _TOLERANCE * scale[owner])
    candidate &= np.isfinite(q)
    if deterministic:
        candidate = _shortest_hops(mdp, candidate, mdp.goal)
    # States that cannot finish almost surely but can still accept keep a max-probability move.
    fallback = ~proper[owner] & can_reach[owner] & allowed
    candidate |= fallback & ~np.isin(owner, owner[candidate])
    policy = np.full(mdp.n_states, -1, dtype=np.int64)
    chosen = np.flatnonzero(candidate)
    states, first = np.unique(owner[chosen], return_index=True)
    policy[states] = chosen[first]
    policy[mdp.goal | ~can_reach] = -1
    return policy


def _choice_sums(mdp: ExplicitMDP[A], x: FloatArray) -> FloatArray:
    """Σ_x' p(x') x[x'] for every choice; infinite entries stay infinite (p > 0 always)."""
    sums = np.bincount(mdp.entry_choice, weights=mdp.entry_prob * x[mdp.entry_dst],
                       minlength=mdp.n_choices)
    return sums.astype(np.float64, copy=False)


def _reverse(mdp: ExplicitMDP[A]) -> tuple[IntArray, IntArray]:
    """Entries sorted by successor, with their offsets: who leads into each state."""
    order = np.argsort(mdp.entry_dst, kind="stable")
    starts = np.zeros(mdp.n_states + 1, dtype=np.int64)
    np.cumsum(np.bincount(mdp.entry_dst, minlength=mdp.n_states), out=starts[1:])
    return order, starts


def _reach(mdp: ExplicitMDP[A], target: BoolArray, allowed: BoolArray) -> BoolArray:
    """States with some path of allowed choices into ``target``: a backward BFS whose every
    level is vectorised, so the work is linear in the entries."""
    order, starts = _reverse(mdp)
    reached = target.copy()
    frontier = np.flatnonzero(target)
    while frontier.size:
        lo, hi = starts[frontier], starts[frontier + 1]
        lengths = hi - lo
        total = int(lengths.sum())
        if total == 0:
            break
        offsets = np.repeat(lo - np.cumsum(lengths) + lengths, lengths) + np.arange(total)
        choices = mdp.entry_choice[order[offsets]]
        choices = choices[allowed[choices]]
        sources = np.unique(mdp.choice_state[choices])
        frontier = sources[~reached[sources]]
        reached[frontier] = True
    return reached


def _almost_sure(mdp: ExplicitMDP[A], target: BoolArray, allowed: BoolArray) -> BoolArray:
    """States that reach ``target`` with probability one under some policy (the Prob1E
    fixpoint): repeatedly drop choices that may leave the candidate set, then keep the states
    that can still reach the target with what remains."""
    keep = np.ones(mdp.n_states, dtype=np.bool_)
    while True:
        leaves = np.bincount(mdp.entry_choice, weights=~keep[mdp.entry_dst],
                             minlength=mdp.n_choices) > 0
        usable = allowed & ~leaves & keep[mdp.choice_state]
        new = _reach(mdp, target & keep, usable)
        if np.array_equal(new, keep):
            return keep
        keep = new


def _segment_reduce(mdp: ExplicitMDP[A], q: FloatArray, fill: float, use_max: bool) -> FloatArray:
    out = np.full(mdp.n_states, fill)
    has = np.diff(mdp.choice_start) > 0
    if mdp.n_choices and has.any():
        op = np.maximum if use_max else np.minimum
        out[has] = op.reduceat(q, mdp.choice_start[:-1][has])
    return out


def _max_probability(
    mdp: ExplicitMDP[A],
    can_reach: BoolArray,
    sure: BoolArray,
    epsilon: float,
    max_iterations: int,
    deadline: float | None,
) -> tuple[FloatArray, int, bool, bool]:
    """MaxProb value iteration from below; exact 0 and 1 regions come from the graph."""
    p = sure.astype(np.float64)
    free = can_reach & ~sure
    if not free.any():
        return p, 0, True, False
    for sweep in range(1, max_iterations + 1):
        new = _segment_reduce(mdp, _choice_sums(mdp, p), 0.0, use_max=True)
        new = np.where(free, new, p)
        change = float(np.max(np.abs(new - p)))
        p = new
        if change < epsilon:
            return p, sweep, True, False
        if deadline is not None and time.monotonic() > deadline:
            return p, sweep, False, True
    return p, max_iterations, False, False


def _min_cost(
    mdp: ExplicitMDP[A],
    allowed: BoolArray,
    absorbing: BoolArray,
    proper: BoolArray,
    deterministic: bool,
    epsilon: float,
    max_iterations: int,
    deadline: float | None,
) -> tuple[FloatArray, int, bool, bool]:
    """Expected-cost value iteration over the allowed choices.

    Deterministic tables start at infinity (Bellman-Ford: exact after at most n sweeps, and
    correct with zero-cost actions); stochastic ones start at zero, which converges from below
    for positive costs on states that are absorbed almost surely (``proper``). Absorbing
    states cost nothing more, failures included: among choices that already maximise the
    probability of acceptance, what a failure "costs" cannot change the choice.
    """
    update = proper & ~absorbing
    if deterministic:
        v = np.where(absorbing & proper, 0.0, math.inf)
    else:
        v = np.where(proper | absorbing, 0.0, math.inf)
    cost = mdp.choice_cost
    if deterministic:
        max_iterations = max(max_iterations, mdp.n_states + 1)  # exact within n sweeps
    for sweep in range(1, max_iterations + 1):
        q = cost + _choice_sums(mdp, v)
        q[~allowed] = math.inf
        new = np.where(update, _segment_reduce(mdp, q, math.inf, use_max=False), v)
        finite = np.isfinite(new)
        same_support = np.array_equal(finite, np.isfinite(v))
        change = float(np.max(np.abs(new[finite] - v[finite]))) if finite.any() else 0.0
        v = new
        if same_support and change < epsilon:
            return v, sweep, True, False
        if deadline is not None and time.monotonic() > deadline:
            return v, sweep, False, True
    return v, max_iterations, False, False


def _shortest_hops(mdp: ExplicitMDP[A], candidate: BoolArray, goal: BoolArray) -> BoolArray:
    """Among cost-optimal choices keep those on a fewest-steps route, so zero-cost cycles
    cannot trap the greedy policy (the hop count strictly decreases along it)."""
    hops = np.where(goal, 0.0, math.inf)
    ones = np.ones(mdp.n_choices)
    while True:
        q = np.where(candidate, ones + hops[mdp.entry_dst], math.inf)
        new = np.minimum(hops, _segment_reduce(mdp, q, math.inf, use_max=False))
        if np.array_equal(new, hops):
            break
        hops = new
    q = np.where(candidate, ones + hops[mdp.entry_dst], math.inf)
    return candidate & np.isfinite(q) & (q == hops[mdp.choice_state])


# --------------------------------------------------------------------------- the product


@dataclass(frozen=True)
class VIResult:
    """The outcome of ``value_iteration``.

    ``value`` is the expected cost from the start until acceptance when ``success_probability``
    is 1 (with unit costs and a deterministic model: the shortest plan's length); when
    acceptance is possible but not certain it is the expected cost until the run accepts or the
    task becomes impossible, and the policy maximises the probability first. ``policy`` covers
    every product state reached from the start from which acceptance is still possible, so
    execution can continue wherever the real world takes it. ``plan`` follows the policy and
    the most likely successor from the start; it is None if that path does not accept.
    """

    status: PlanStatus
    """SOLVED, UNSOLVABLE, TOO_LARGE (``state_limit``) or TIMEOUT."""
    message: str
    start: ProductState | None = field(repr=False)
    value: float
    success_probability: float
    expanded: int
    iterations: int
    converged: bool
    seconds: float
    policy: Mapping[ProductState, GroundAction] = field(repr=False)
    plan: tuple[GroundAction, ...] | None
    state_limit: int
    _index: Mapping[ProductState, int] = field(default_factory=dict, repr=False, compare=False)
    _mdp: ExplicitMDP[GroundAction] | None = field(default=None, repr=False, compare=False)
    _solution: MDPSolution | None = field(default=None, repr=False, compare=False)

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    def success_within(self, horizon: int) -> float:
        """Probability that the policy accepts within ``horizon`` actions, under the model:
        what bounded Monte-Carlo rollouts in the world estimate."""
        if self._mdp is None or self._solution is None or self.start is None:
            return 1.0 if self.plan == () else 0.0
        mdp, policy = self._mdp, self._solution.policy
        active = np.flatnonzero(policy >= 0)
        chosen = policy[active]
        lo, hi = mdp.entry_start[chosen], mdp.entry_start[chosen + 1]
        lengths = hi - lo
        idx = np.repeat(lo - np.cumsum(lengths) + lengths, lengths) + np.arange(int(lengths.sum()))
        owner = np.repeat(active, lengths)
        dst, prob = mdp.entry_dst[idx], mdp.entry_prob[idx]
        p = mdp.goal.astype(np.float64)
        for _ in range(horizon):
            step = np.bincount(owner, weights=prob * p[dst], minlength=mdp.n_states)
            p = np.where(mdp.goal, 1.0, step)
        return float(p[self._index[self.start]])


def value_iteration(
    model: LearnedModel,
    universe: Universe,
    init: State,
    automaton: AutomatonLike,
    *,
    costs: CostFunction | None = None,
    state_limit: int = 200_000,
    epsilon: float = 1e-9,
    max_iterations: int = 10_000,
    timeout: float | None = None,
    reduce: bool = True,
) -> VIResult:
    """Solve the instruction on the product MDP; see ``VIResult`` for what comes back.

    ``costs`` gives the cost of each ground action (e.g. the skills' step counts), unit when
    omitted; a stochastic model needs them positive. Exploration stops with status
    TOO_LARGE once more than ``state_limit`` product states are reachable, and with
    ``timeout`` after ``timeout`` seconds, instead of exhausting memory or time. With
    ``reduce`` (the default) the atoms nothing reads are left out of the states
    (``projection``), after the kept-for-safety conditions the model's own invariants
    imply from ``init`` are dropped (``core.invariants``: Room's ``Visited(X)`` beside
    ``At(X)``): the same values over fewer states; ``reduce=False`` keeps them.
    """
    started = time.monotonic()
    deadline = None if timeout is None else started + timeout
    live = live_states(automaton)
    q0 = automaton.step(automaton.initial, frozenset(init))
    if reduce:  # kept conditions the model's invariants imply need not be read
        model = without_implied(model, init)
    project = projection(model, automaton) if reduce else _whole
    start: ProductState = (q0, project(init))
    outcome = _decided_at_start(automaton, live, q0)
    if outcome is None:
        task = _ProductTask(model, universe, start, automaton, live, costs, state_limit,
                            project)
        outcome = _explore_and_solve(task, epsilon, max_iterations, timeout, deadline)
    status, message, changes = outcome
    if "policy" in changes:
        changes["policy"] = ProjectedPolicy(changes["policy"], project)
    blank = VIResult(status=PlanStatus.UNSOLVABLE, message="", start=start, value=math.inf,
                     success_probability=0.0, expanded=0, iterations=0, converged=True,
                     seconds=0.0, policy={}, plan=None, state_limit=state_limit)
    return dataclasses.replace(blank, status=status, message=message,
                               seconds=time.monotonic() - started, **changes)


def projection(model: LearnedModel, automaton: AutomatonLike) -> Callable[[State], State]:
    """States without the atoms nothing reads: no rule's precondition mentions their
    predicate, no guard of the automaton mentions the atom, and costs are per action.
    Two states that differ only there have the same successors (up to those atoms), the
    same labels for the automaton and the same costs, hence the same value; in Room that
    is ``Visited`` unless the instruction names the room, which otherwise multiplies the
    states by up to 2^rooms. An automaton that does not list its atoms keeps every state
    whole."""
    atoms = getattr(automaton, "atoms", None)
    if atoms is None:
        return _whole
    read = {literal.atom.predicate for rule in model.rules for literal in rule.precondition}
    named = frozenset(atoms)  # ground atoms: the guards read these and no others
    if not {predicate.name for predicate in model.signature.predicates} - read:
        return _whole

    def project(state: State) -> State:
        return frozenset(a for a in state if a.predicate in read or a in named)
    return project


def _whole(state: State) -> State:
    return state


class ProjectedPolicy(Mapping[ProductState, GroundAction]):
    """The policy over projected states, looked up with whole ones: execution asks with
    the world's state, which holds the atoms the planner left out."""

    def __init__(self, policy: Mapping[ProductState, GroundAction],
                 project: Callable[[State], State]) -> None:
        self._policy = policy
        self._project = project

    def __getitem__(self, key: ProductState) -> GroundAction:
        q, state = key
        return self._policy[(q, self._project(state))]

    def __iter__(self) -> Iterator[ProductState]:
        return iter(self._policy)

    def __len__(self) -> int:
        return len(self._policy)


_Outcome = tuple[PlanStatus, str, dict[str, Any]]
"""A status, its message and the ``VIResult`` fields that differ from an empty answer."""


def _decided_at_start(automaton: AutomatonLike, live: Set[int], q0: int) -> _Outcome | None:
    """The answer when the initial label alone settles the task, else None."""
    if q0 not in live:
        return (PlanStatus.UNSOLVABLE,
                f"the initial label already leads the automaton to q{q0}, "
                "from which no accepting state is reachable", {})
    if q0 in automaton.accepting:
        return (PlanStatus.SOLVED, "the initial state already satisfies the instruction",
                {"value": 0.0, "success_probability": 1.0, "plan": ()})
    return None


@dataclass(frozen=True)
class _ProductTask:
    """What ``_explore_product`` expands: the model's MDP times the automaton, from ``start``."""

    model: LearnedModel
    universe: Universe
    start: ProductState
    automaton: AutomatonLike
    live: Set[int]
    costs: CostFunction | None
    state_limit: int
    project: Callable[[State], State] = _whole
    """Drops the atoms nothing reads (``projection``)."""


def _explore_and_solve(
    task: _ProductTask,
    epsilon: float,
    max_iterations: int,
    timeout: float | None,
    deadline: float | None,
) -> _Outcome:
    """Build the product MDP and solve it; running out of states or time is an answer too."""
    try:
        mdp, states, expanded = _explore_product(task, deadline)
    except (StateLimitReached, DeadlineReached) as exc:
        status = (PlanStatus.TOO_LARGE if isinstance(exc, StateLimitReached)
                  else PlanStatus.TIMEOUT)
        return status, str(exc), {"expanded": exc.expanded}
    solution = solve_mdp(mdp, epsilon=epsilon, max_iterations=max_iterations, deadline=deadline)
    fields = _solution_fields(mdp, states, expanded, solution)
    if solution.timed_out:
        return (PlanStatus.TIMEOUT,
                f"value iteration stopped at the {timeout:g} s timeout after "
                f"{solution.sweeps} sweeps", fields)
    if solution.success[0] <= 0.0:
        return (PlanStatus.UNSOLVABLE,
                f"none of the {len(fields['_index'])} reachable product states "
                "accepts: the instruction cannot be satisfied in the model", fields)
    plan, why = _most_likely_plan(mdp, solution.policy)
    message = _solved_message(float(solution.value[0]), float(solution.success[0]), why,
                              solution.converged, max_iterations)
    return PlanStatus.SOLVED, message, {**fields, "plan": plan}


def _solution_fields(
    mdp: ExplicitMDP[GroundAction],
    states: list[ProductState | None],
    expanded: int,
    solution: MDPSolution,
) -> dict[str, Any]:
    """The ``VIResult`` fields of a solved table, keyed by product state rather than index."""
    index = {x: i for i, x in enumerate(states) if x is not None}
    policy = {x: mdp.choice_label[c] for x, c in zip(states, solution.policy, strict=True)
              if c >= 0 and x is not None}
    return {
        "expanded": expanded, "value": float(solution.value[0]),
        "success_probability": float(solution.success[0]),
        "iterations": solution.sweeps, "converged": solution.converged, "policy": policy,
        "_index": index, "_mdp": mdp, "_solution": solution,
    }


def _solved_message(
    value: float, success: float, why: str, converged: bool, max_iterations: int
) -> str:
    """What a SOLVED answer tells: how sure acceptance is, and what the plan or sweeps lack."""
    if success >= 1.0:
        message = f"acceptance is certain; expected cost {value:g}"
    else:
        message = (f"acceptance is reachable with probability {success:.6g} only; the policy "
                   "maximises it, then minimises the expected cost")
    if why:
        message += f"; {why}"
    if not converged:
        message += f"; value iteration had not converged after {max_iterations} sweeps"
    return message


def _explore_product(
    task: _ProductTask, deadline: float | None
) -> tuple[ExplicitMDP[GroundAction], list[ProductState | None], int]:
    """Breadth-first expansion with the model's full distributions. All successors in dead
    automaton states share one sink (index kept as ``None`` in the state list), since they
    are equally hopeless and need no expansion."""
    model, universe, costs = task.model, task.universe, task.costs
    found = _ProductStates(task.start, task.automaton, task.live, task.state_limit)
    action_cost: dict[GroundAction, float] = {}
    while found.queue:
        i, (q, state) = found.next_to_expand(deadline)
        for action in model.applicable_actions(state, universe):
            outcomes = [(task.project(nxt), p)
                        for nxt, p in model.distribution(state, action, universe)]
            successors = found.successors(q, outcomes)
            if list(successors) == [i]:
                continue  # certainly changes nothing: never worth its cost
            if action not in action_cost:
                action_cost[action] = 1.0 if costs is None else float(costs(action))
            total = sum(successors.values())
            found.builder.add_choice(i, action_cost[action], action,
                                     [(j, p / total) for j, p in successors.items()])
    return found.builder.build(), found.states, found.expanded


class _ProductStates:
    """The product states ``_explore_product`` has found, numbered in discovery order (which
    is also the builder's state order), and the queue of those still to expand."""

    def __init__(self, start: ProductState, automaton: AutomatonLike, live: Set[int],
                 state_limit: int) -> None:
        self.automaton = automaton
        self.live = live
        self.state_limit = state_limit
        self.builder: MDPBuilder[GroundAction] = MDPBuilder()
        self.states: list[ProductState | None] = [start]
        self.index: dict[ProductState, int] = {start: self.builder.add_state(False)}
        self.sink: int | None = None
        self.queue = deque([0])
        self.expanded = 0

    def next_to_expand(self, deadline: float | None) -> tuple[int, ProductState]:
        """Dequeue the next state, counting it, and stop at the deadline (checked sparsely)."""
        i = self.queue.popleft()
        node = self.states[i]
        assert node is not None
        self.expanded += 1
        if deadline is not None and self.expanded % _DEADLINE_CHECK_EVERY == 0 \
                and time.monotonic() > deadline:
            raise DeadlineReached("the timeout passed while exploring the product "
                                  f"({self.expanded} states expanded)", self.expanded)
        return i, node

    def successors(self, q: int, distribution: Sequence[tuple[State, float]]) -> dict[int, float]:
        """Index -> probability of the outcomes, merged where they meet in the product."""
        successors: dict[int, float] = {}
        for nxt, p in distribution:
            if p <= 0.0:
                continue
            j = self._place(self.automaton.step(q, frozenset(nxt)), nxt)
            successors[j] = successors.get(j, 0.0) + p
        return successors

    def _place(self, q2: int, nxt: State) -> int:
        """The index of product state (q2, nxt): the shared sink if q2 is dead, else its own,
        added (and queued unless accepting) when first seen."""
        if q2 not in self.live:
            if self.sink is None:
                self.sink = self.builder.add_state(False)
                self.states.append(None)
            return self.sink
        child = (q2, nxt)
        j = self.index.get(child, -1)
        if j >= 0:
            return j
        if self.builder.n_states >= self.state_limit:
            raise StateLimitReached(
                f"more than state_limit={self.state_limit} product states are "
                f"reachable (stopped after expanding {self.expanded}); raise "
                "state_limit or simplify the task", self.expanded)
        j = self.builder.add_state(q2 in self.automaton.accepting)
        self.index[child] = j
        self.states.append(child)
        if q2 not in self.automaton.accepting:
            self.queue.append(j)
        return j


def _most_likely_plan(
    mdp: ExplicitMDP[A], policy: IntArray, start: int = 0
) -> tuple[tuple[A, ...] | None, str]:
    """Follow the policy from ``start``, taking each action's most likely outcome (the most
    likely *change* when failing is likelier), until a goal; None with a reason otherwise."""
    plan: list[A] = []
    seen = {start}
    x = start
    while not mdp.goal[x]:
        c = int(policy[x])
        if c < 0:
            return None, "the most likely run reaches a state where the task has failed"
        plan.append(mdp.choice_label[c])
        outcomes = sorted(mdp.successors(c), key=lambda kv: -kv[1])
        moves = [d for d, _ in outcomes if d != x]
        x = moves[0] if moves else outcomes[0][0]
        if x in seen:
            return None, "the most likely run loops, so no single plan is given"
        seen.add(x)
    return tuple(plan), ""
