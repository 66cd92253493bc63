"""Rules: typed parameters, literal preconditions and probabilistic effects.

A rule is one way an operator behaves (one effect cluster, one precondition); an
operator (``OperatorSignature``) may have several. A rule's first ``arity`` parameters are
the arguments of the ground action it explains; any further parameters are *effect
variables* (objects the effect touches that the action does not name, such as the
key colour ``C`` in ``FromTo(X,Y)``); they are bound by the precondition, exactly as
PDDL binds extra action parameters.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

from ltl2pddl.core.symbols import Atom, GroundAction, State, Universe
from ltl2pddl.errors import InputError

Binding = Mapping[str, str]


@dataclass(frozen=True, order=True)
class LiftedAtom:
    """A predicate applied to variables."""

    predicate: str
    args: tuple[str, ...] = ()

    def ground(self, binding: Binding) -> Atom:
        return Atom(self.predicate, tuple(binding[v] for v in self.args))

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.args)})"


@dataclass(frozen=True, order=True)
class Literal:
    """A precondition literal: ``[¬][∃Z:type] p(...)``.

    ``exists`` lists the variables (with types) quantified inside the literal, so
    ``Literal(RoomHasKey(X,C), positive=False, exists=(("C","color"),))`` reads
    "room X holds no key".
    """

    atom: LiftedAtom
    positive: bool = True
    exists: tuple[tuple[str, str], ...] = ()

    def holds(self, index: StateIndex, binding: Binding) -> bool:
        if not self.exists:
            truth = self.atom.ground(binding) in index.atoms
        else:
            truth = index.exists(self.atom, binding, {v for v, _ in self.exists})
        return truth == self.positive

    def __str__(self) -> str:
        body = str(self.atom)
        if self.exists:
            body = "∃" + ",".join(v for v, _ in self.exists) + " " + body
        return body if self.positive else "¬" + body


@dataclass(frozen=True)
class Effect:
    """Add and delete lists; applied delete-then-add, as in PDDL."""

    add: frozenset[LiftedAtom] = frozenset()
    delete: frozenset[LiftedAtom] = frozenset()

    @property
    def variables(self) -> frozenset[str]:
        return frozenset(v for a in self.add | self.delete for v in a.args)

    def apply(self, state: State, binding: Binding) -> State:
        deleted = {a.ground(binding) for a in self.delete}
        added = {a.ground(binding) for a in self.add}
        return frozenset((state - deleted) | added)

    def is_empty(self) -> bool:
        return not self.add and not self.delete

    def __str__(self) -> str:
        parts = [str(a) for a in sorted(self.add)] + ["¬" + str(a) for a in sorted(self.delete)]
        return ", ".join(parts) if parts else "(no change)"


@dataclass(frozen=True)
class Outcome:
    effect: Effect
    probability: float = 1.0


class StateIndex:
    """A state indexed by predicate, so existential literals need no full scan."""

    def __init__(self, state: State, universe: Universe) -> None:
        self.atoms = state
        self.universe = universe
        self.by_predicate: dict[str, set[tuple[str, ...]]] = defaultdict(set)
        for atom in state:
            self.by_predicate[atom.predicate].add(atom.args)
        # (predicate, argument positions) -> the tuples of objects at those positions,
        # built on first use: an existential literal is then one set look-up
        self._projections: dict[tuple[str, tuple[int, ...]], set[tuple[str, ...]]] = {}

    def fits(self, obj: str, type_name: str) -> bool:
        """Whether ``obj`` may bind a parameter of ``type_name`` (PDDL typing)."""
        return self.universe.fits(obj, type_name)

    def exists(self, atom: LiftedAtom, binding: Binding, quantified: set[str]) -> bool:
        bound = tuple(k for k, var in enumerate(atom.args) if var not in quantified)
        if len(atom.args) - len(bound) == len(quantified & set(atom.args)):
            # each quantified variable occurs once: only the bound positions must match
            key = (atom.predicate, bound)
            projection = self._projections.get(key)
            if projection is None:
                projection = {tuple(args[k] for k in bound)
                              for args in self.by_predicate.get(atom.predicate, ())}
                self._projections[key] = projection
            return tuple(binding[atom.args[k]] for k in bound) in projection
        for args in self.by_predicate.get(atom.predicate, ()):
            local: dict[str, str] = {}
            for var, obj in zip(atom.args, args, strict=True):
                if var in quantified:
                    if local.setdefault(var, obj) != obj:
                        break
                elif binding[var] != obj:
                    break
            else:
                return True
        return False


@dataclass(frozen=True)
class Rule:
    """One way an operator behaves: where ``precondition`` holds, one of ``outcomes`` happens.

    ``operator`` names the operator (``OperatorSignature``) the rule belongs to; ``name``
    is the rule's own (``FromTo_2``), which the PDDL export uses for its action, since
    an operator learned as several rules is exported as several actions.
    """

    name: str
    operator: str
    parameters: tuple[tuple[str, str], ...]
    arity: int
    precondition: tuple[Literal, ...]
    outcomes: tuple[Outcome, ...]
    support: int = 0
    kept_for_safety: tuple[Literal, ...] = ()
    """Literals of ``precondition`` that no failure in the data required: they held
    wherever the effect was seen, so the learner keeps them rather than risk a plan the
    world rejects (``learners.completion``). More data showing the effect without one of
    them would drop it."""

    def __post_init__(self) -> None:
        stray = [str(lit) for lit in self.kept_for_safety if lit not in self.precondition]
        if stray:
            raise InputError(f"rule {self.name}: kept_for_safety lists {', '.join(stray)}, "
                             "which the precondition does not hold")

    @property
    def effect_variables(self) -> tuple[tuple[str, str], ...]:
        return self.parameters[self.arity :]

    @property
    def required_precondition(self) -> tuple[Literal, ...]:
        """The literals of the precondition that failures in the data required."""
        return tuple(lit for lit in self.precondition if lit not in self.kept_for_safety)

    @property
    def no_change_probability(self) -> float:
        return max(0.0, 1.0 - sum(o.probability for o in self.outcomes))

    def bindings(
        self, index: StateIndex, action: GroundAction
    ) -> Iterator[dict[str, str]]:
        """All bindings of the parameters under which the precondition holds."""
        if action.operator != self.operator or len(action.args) != self.arity:
            return
        base: dict[str, str] = {}
        for (var, _), obj in zip(self.parameters[: self.arity], action.args, strict=True):
            if base.setdefault(var, obj) != obj:
                return
        extra = self.effect_variables
        domains = [index.universe.of_type(t) for _, t in extra]
        for combo in itertools.product(*domains):
            binding = dict(base)
            binding.update({v: o for (v, _), o in zip(extra, combo, strict=True)})
            if all(lit.holds(index, binding) for lit in self.precondition):
                yield binding

    def applicable_bindings(self, index: StateIndex) -> Iterator[dict[str, str]]:
        """Every binding of *all* parameters (arguments included) satisfying the precondition.

        Planners over the explicit model need the applicable ground actions of a state
        without trying every grounding: positive literals are joined against the state
        first, so only the few candidates they allow are checked further.
        """
        yield from satisfying_bindings(self.precondition, self.parameters, index)

    def format(self, kept: bool = True) -> str:
        """The paper's notation: ``FromTo(X,Y): pre At(X), Connect(X,Y); eff At(Y)``.
        ``kept=False`` counts the literals kept for safety instead of listing them: the
        paper's rules at a glance, where the safe model keeps a dozen invariants beside."""
        head = f"{self.operator}({','.join(v for v, _ in self.parameters[: self.arity])})"
        pre = ", ".join(str(lit) for lit in self.required_precondition) or "(always)"
        if self.kept_for_safety and kept:
            pre += "; kept for safety " + ", ".join(str(lit) for lit in self.kept_for_safety)
        elif self.kept_for_safety:
            pre += f" (+{len(self.kept_for_safety)} kept for safety)"
        effs = []
        for outcome in self.outcomes:
            text = str(outcome.effect)
            if len(self.outcomes) > 1 or outcome.probability < 1.0:
                text += f" [p={outcome.probability:.2f}]"
            effs.append(text)
        return f"{head}: pre {pre}; eff {' | '.join(effs)}"


def satisfying_bindings(
    literals: Sequence[Literal],
    parameters: Sequence[tuple[str, str]],
    index: StateIndex,
) -> Iterator[dict[str, str]]:
    """Bindings of ``parameters`` under which every literal holds, by joining the
    positive plain literals against the state first."""
    joins = [lit for lit in literals if lit.positive and not lit.exists]
    rest = [lit for lit in literals if lit not in joins]
    types = dict(parameters)

    def extend(k: int, binding: dict[str, str]) -> Iterator[dict[str, str]]:
        if k == len(joins):
            free = [v for v, _ in parameters if v not in binding]
            domains = [index.universe.of_type(types[v]) for v in free]
            for combo in itertools.product(*domains):
                full = dict(binding)
                full.update(zip(free, combo, strict=True))
                if all(lit.holds(index, full) for lit in rest):
                    yield full
            return
        atom = joins[k].atom
        for args in index.by_predicate.get(atom.predicate, ()):
            new = dict(binding)
            for var, obj in zip(atom.args, args, strict=True):
                if var not in new and not index.fits(obj, types[var]):
                    break
                if new.setdefault(var, obj) != obj:
                    break
            else:
                yield from extend(k + 1, new)

    yield from extend(0, {})


def successor_distribution(
    rules: Sequence[Rule], state: State, action: GroundAction, universe: Universe
) -> list[tuple[State, float]]:
    """Φ(s' | s, a): the first matching rule decides (rules come most specific first).

    No matching rule means the operator fails and the state stays as it was — the
    paper's convention for failed operators.
    """
    index = StateIndex(state, universe)
    for rule in rules:
        binding = next(rule.bindings(index, action), None)
        if binding is None:
            continue
        dist: dict[State, float] = defaultdict(float)
        for outcome in rule.outcomes:
            dist[outcome.effect.apply(state, binding)] += outcome.probability
        if rule.no_change_probability > 0:
            dist[state] += rule.no_change_probability
        return sorted(dist.items(), key=lambda kv: -kv[1])
    return [(state, 1.0)]
