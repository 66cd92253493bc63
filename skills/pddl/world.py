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
from ltl2pddl.errors import InputError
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


class UPWorld(WorldBase):
    """A ``SymbolicWorld`` whose transitions are decided by UP's ``SequentialSimulator``.

    The world is deterministic and always starts from the problem's initial state.
    Our ``State`` is updated from the simulator's successor by reading back only the
    fluents the action's effects touch, which keeps a step cheap.

    ``local_actions`` asks the simulator (``is_applicable``) about the groundings not
    ruled out by *static* predicates (those no action changes: a false static
    precondition is false forever) — the pruning UP's own grounder does. We prune
    ourselves because UP 1.3's ``get_applicable_actions`` crashes on logistics (its
    pruning removes an object twice when a parameter occurs in two static
    preconditions). Applicability is then kept up to date incrementally: after a
    step only the groundings whose precondition mentions a changed atom are asked
    again (lazily, at the next ``local_actions``), since UP's answer depends on
    nothing else. ``check_local_actions`` asks about every candidate, for tests of
    that bookkeeping.

    UP counts a grounding its grounder finds meaningless (no effects at all) as
    inapplicable; ``model_from_up`` would call it a successful no-op. No IPC domain
    here has such an action.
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
        self._watch_atoms: dict[Atom, list[int]] = {}
        self._watch_predicates: dict[str, list[int]] = {}
        for i, ground in enumerate(self._candidates):
            atoms, predicates = self._precondition_keys(ground)
            for atom in atoms:
                self._watch_atoms.setdefault(atom, []).append(i)
            for predicate in predicates:
                self._watch_predicates.setdefault(predicate, []).append(i)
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
            self._applicable = [self._is_applicable(g) for g in self._candidates]
            if self._state is self._initial_state:
                self._initial_applicable = list(self._applicable)
        elif self._dirty:
            for i in self._dirty:
                self._applicable[i] = self._is_applicable(self._candidates[i])
        self._dirty.clear()
        return [g for g, ok in zip(self._candidates, self._applicable, strict=True) if ok]

    def check_local_actions(self) -> list[GroundAction]:
        """``local_actions`` recomputed from scratch by the simulator (slow; for tests)."""
        return [g for g in self._candidates if self._is_applicable(g)]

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
        try:
            successor = self._simulator.apply(
                self._up_state, grounding.action, grounding.parameters
            )
        except UPInvalidActionError:
            # UP raises (rather than returning None) for groundings its grounder
            # pruned, e.g. ones whose static preconditions are false.
            successor = None
        if successor is None:
            return ExecutionResult(self._state, False, 1.0)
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
    def _is_applicable(self, ground: GroundAction) -> bool:
        grounding = self._grounding(ground)
        return bool(
            self._simulator.is_applicable(self._up_state, grounding.action, grounding.parameters)
        )

    def _mark_dirty(self, changed: frozenset[Atom]) -> None:
        """Remember whose applicability may have changed; asked on the next local_actions."""
        for atom in changed:
            self._dirty.update(self._watch_atoms.get(atom, ()))
            self._dirty.update(self._watch_predicates.get(atom.predicate, ()))

    def _precondition_keys(self, ground: GroundAction) -> tuple[set[Atom], set[str]]:
        """The atoms (and, for existential literals, predicates) UP's answer depends on."""
        op = self._signature.operator(ground.operator)
        binding = {v: o for (v, _), o in zip(op.parameters, ground.args, strict=True)}
        atoms: set[Atom] = set()
        predicates: set[str] = set()
        for literal in self._preconditions[ground.operator]:
            if literal.exists:
                predicates.add(literal.atom.predicate)
            else:
                atoms.add(literal.atom.ground(binding))
        return atoms, predicates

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
