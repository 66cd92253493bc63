"""Any PDDL problem as a world to explore, driven by unified-planning's simulator."""

from __future__ import annotations

import random
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from unified_planning.exceptions import UPInvalidActionError
from unified_planning.model import FNode, Problem
from unified_planning.shortcuts import SequentialSimulator

from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Signature,
    State,
    Universe,
)
from ltl2pddl.core.world import ExecutionResult, WorldBase
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import EngineError, InputError
from ltl2pddl.io.pddl_reader import (
    action_precondition,
    atom_of,
    initial_state_from_up,
    signature_from_up,
    universe_from_up,
)


@dataclass(frozen=True)
class _Grounding:
    """What UPWorld needs to run one ground action through UP, computed once."""

    action: Any
    parameters: tuple[FNode, ...]
    effects: tuple[tuple[Atom, FNode], ...]


@dataclass(frozen=True)
class _Check:
    """One candidate's precondition, ground: what must be in the state and what must not.

    ``some`` holds an existential literal as the set of ground atoms it ranges over,
    with its sign: ``∃Z p(a,Z)`` holds when the state meets that set.
    """

    present: frozenset[Atom]
    absent: frozenset[Atom]
    some: tuple[tuple[frozenset[Atom], bool], ...]

    @property
    def atoms(self) -> frozenset[Atom]:
        """Every atom the answer depends on: what a step must change to change it."""
        return self.present | self.absent | frozenset().union(*(o for o, _ in self.some))

    def holds(self, state: State) -> bool:
        return (
            self.present <= state
            and self.absent.isdisjoint(state)
            and all((not options.isdisjoint(state)) == positive for options, positive in self.some)
        )


class UPWorld(WorldBase):
    """A ``SymbolicWorld`` whose transitions are decided by UP's ``SequentialSimulator``.

    The world is deterministic and always starts from the problem's initial state.
    Our ``State`` is updated from the simulator's successor by reading back only the
    fluents the action's effects touch, which keeps a step cheap.

    Candidates are the groundings not ruled out by *static* predicates (those no
    action changes: a false static precondition is false forever) — the pruning UP's
    own grounder does. We prune ourselves because UP 1.3's ``get_applicable_actions``
    crashes on logistics (its pruning removes an object twice when a parameter occurs
    in two static preconditions).

    Applicability is decided here, not by asking UP's ``is_applicable`` per grounding
    and state: that call re-grounds and re-evaluates expressions and cost 90% of a
    random walk (5 walks on depot p02: 14.5 s that way, 1.2 s this way; the walks are
    the same). What ``pddl_reader`` accepts is a conjunction of literals, so a
    candidate's precondition grounds once into atoms that must be present or absent
    (``_Check``) and holds when our ``State`` says so.
    Whatever UP's grounder alone decides (it may call a grounding meaningless, hence
    never applicable, e.g. when its conditions simplify to false) is asked of UP once
    per candidate whose literals first hold. Every successful step still runs through
    UP's simulator, which must agree (a disagreement raises). After a step only the
    candidates whose precondition mentions a changed atom are evaluated again
    (lazily, at the next ``local_actions``). ``check_local_actions`` and
    ``simulator_applicable`` ask UP itself, for the tests that hold the two to the
    same answers (an action without effects is a successful no-op in both).
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._signature = signature_from_up(problem)
        self._universe = universe_from_up(problem, self._signature)
        self._simulator = SequentialSimulator(problem=problem)
        self._closed = False
        self._em = problem.environment.expression_manager
        self._up_objects = {o.name: o for o in problem.all_objects}
        self._preconditions = {a.name: action_precondition(a) for a in problem.actions}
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
        self._index = {g: i for i, g in enumerate(self._candidates)}
        self._checks = [self._check(g) for g in self._candidates]
        self._meaningful: list[bool | None] = [None] * len(self._candidates)
        self._watch: dict[Atom, list[int]] = {}
        for i, check in enumerate(self._checks):
            for atom in check.atoms:
                self._watch.setdefault(atom, []).append(i)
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

    def close(self) -> None:
        """Release UP's simulator (``Engine.destroy``) once; closing again does nothing."""
        if not self._closed:
            self._closed = True
            self._simulator.destroy()

    def local_actions(self) -> list[GroundAction]:
        """The ground actions applicable now, in a fixed order (reproducible sampling)."""
        if self._applicable is None:
            self._applicable = [self._applicable_at(i) for i in range(len(self._candidates))]
            if self._state is self._initial_state:
                self._initial_applicable = list(self._applicable)
        elif self._dirty:
            for i in self._dirty:
                self._applicable[i] = self._applicable_at(i)
        self._dirty.clear()
        return [g for g, ok in zip(self._candidates, self._applicable, strict=True) if ok]

    def check_local_actions(self) -> list[GroundAction]:
        """``local_actions`` recomputed from scratch by UP's simulator (slow; for tests)."""
        return [g for g in self._candidates if self.simulator_applicable(g)]

    def simulator_applicable(self, ground: GroundAction) -> bool:
        """UP's own answer for ``ground`` in the current state (the oracle tests compare to)."""
        grounding = self._grounding(ground)
        return bool(
            self._simulator.is_applicable(self._up_state, grounding.action, grounding.parameters)
        )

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
        index = self._index.get(action)
        if index is None or not self._applicable_at(index):
            return ExecutionResult(self._state, False, 1.0)
        try:
            successor = self._simulator.apply(
                self._up_state, grounding.action, grounding.parameters
            )
        except UPInvalidActionError:
            successor = None
        if successor is None:
            raise EngineError(
                f"{action}: UP's simulator rejects an action whose precondition holds "
                f"in {sorted(map(str, self._state))}"
            )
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
    def _applicable_at(self, index: int) -> bool:
        if not self._checks[index].holds(self._state):
            return False
        meaningful = self._meaningful[index]
        if meaningful is None:
            # UP raises for a grounding its grounder calls meaningless; that depends
            # on the grounding alone, so one question per candidate settles it.
            grounding = self._grounding(self._candidates[index])
            try:
                self._simulator.get_unsatisfied_conditions(
                    self._up_state, grounding.action, grounding.parameters
                )
                meaningful = True
            except UPInvalidActionError:
                meaningful = False
            self._meaningful[index] = meaningful
        return meaningful

    def _check(self, ground: GroundAction) -> _Check:
        op = self._signature.operator(ground.operator)
        binding = {v: o for (v, _), o in zip(op.parameters, ground.args, strict=True)}
        present: set[Atom] = set()
        absent: set[Atom] = set()
        some: list[tuple[frozenset[Atom], bool]] = []
        for literal in self._preconditions[ground.operator]:
            if not literal.exists:
                (present if literal.positive else absent).add(literal.atom.ground(binding))
                continue
            options: set[Atom] = set()
            bindings = [dict(binding)]
            for var, type_name in literal.exists:
                objects = self._universe.of_type(type_name)
                bindings = [b | {var: o} for b in bindings for o in objects]
            options.update(literal.atom.ground(b) for b in bindings)
            some.append((frozenset(options), literal.positive))
        return _Check(frozenset(present), frozenset(absent), tuple(some))

    def _mark_dirty(self, changed: frozenset[Atom]) -> None:
        """Remember whose applicability may have changed; asked on the next local_actions."""
        for atom in changed:
            self._dirty.update(self._watch.get(atom, ()))

    def _grounding(self, ground: GroundAction) -> _Grounding:
        cached = self._groundings.get(ground)
        if cached is not None:
            return cached
        try:
            signature = self._signature.operator(ground.operator)
        except KeyError:
            raise InputError(f"{ground}: unknown operator {ground.operator!r}") from None
        if len(ground.args) != signature.arity:
            raise InputError(f"{ground}: {ground.operator} takes {signature.arity} arguments")
        for (var, type_name), obj in zip(signature.parameters, ground.args, strict=True):
            if not self._universe.has(obj) or not self._signature.is_subtype(
                self._universe.get(obj).type, type_name
            ):
                raise InputError(f"{ground}: {obj!r} is not an object of type {type_name} ({var})")
        em = self._em
        action = self.problem.action(ground.operator)
        objects = [self._up_objects[name] for name in ground.args]
        params = tuple(em.ObjectExp(o) for o in objects)
        binding = {p.name: o for p, o in zip(action.parameters, objects, strict=True)}
        effects = []
        for effect in action.effects:
            fargs = [binding[a.parameter().name] for a in effect.fluent.args]
            fexp = em.FluentExp(effect.fluent.fluent(), [em.ObjectExp(o) for o in fargs])
            effects.append((atom_of(fexp), fexp))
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
    early at a dead end (no applicable action). Same seed, same dataset. A world built
    here from a ``Problem`` is closed here; a given ``UPWorld`` is left to its owner.
    """
    world = problem if isinstance(problem, UPWorld) else UPWorld(problem)
    try:
        data = collect_dataset(
            world, trajectories, max_steps, seed=seed, local_probability=local_probability,
            progress=progress, reset_seed=lambda _: 0, description="random walk",
        )
    finally:
        if world is not problem:
            world.close()
    data.metadata.update({"source": "random_walk", "problem": world.problem.name})
    return data
