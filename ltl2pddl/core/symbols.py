"""Grounded symbolic values: what an environment's labelling function produces.

Everything here is a frozen dataclass so that states can be hashed, compared and
used as dictionary keys by learners and planners without defensive copies.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field

from ltl2pddl.errors import InputError, UnknownName

OBJECT_TYPE = "object"


@dataclass(frozen=True, order=True)
class Object:
    """A named thing in the world; ``type`` is its most specific type."""

    name: str
    type: str = OBJECT_TYPE

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Predicate:
    """A relation symbol with the types of its arguments."""

    name: str
    types: tuple[str, ...] = ()

    @property
    def arity(self) -> int:
        return len(self.types)


@dataclass(frozen=True, order=True)
class Atom:
    """A predicate applied to objects (by name): ``At(r1)``."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.args)})"


State = frozenset[Atom]


def format_state(state: Iterable[Atom]) -> str:
    return "{" + ", ".join(sorted(str(a) for a in state)) + "}"


@dataclass(frozen=True, order=True)
class GroundAction:
    """An operator applied to objects: ``FromTo(r1,r2)``."""

    operator: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.operator}({','.join(self.args)})"


@dataclass(frozen=True)
class Transition:
    """One step ``(s, a, s')``; ``cost`` is what the low level paid (steps), if known."""

    state: State
    action: GroundAction
    next_state: State
    cost: float | None = None

    @property
    def added(self) -> frozenset[Atom]:
        return self.next_state - self.state

    @property
    def deleted(self) -> frozenset[Atom]:
        return self.state - self.next_state

    @property
    def changed(self) -> bool:
        return self.state != self.next_state


@dataclass(frozen=True)
class OperatorSignature:
    """The name and typed parameters of an operator the agent can attempt."""

    name: str
    parameters: tuple[tuple[str, str], ...] = ()

    @property
    def arity(self) -> int:
        return len(self.parameters)

    def __str__(self) -> str:
        return f"{self.name}({','.join(v for v, _ in self.parameters)})"


@dataclass(frozen=True)
class Signature:
    """The vocabulary of a domain: types (with parents), predicates and operators."""

    name: str
    predicates: tuple[Predicate, ...]
    operators: tuple[OperatorSignature, ...]
    type_parents: tuple[tuple[str, str | None], ...] = ((OBJECT_TYPE, None),)
    _pred_index: Mapping[str, Predicate] = field(
        init=False, repr=False, compare=False, hash=False
    )
    _op_index: Mapping[str, OperatorSignature] = field(
        init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "_pred_index", {p.name: p for p in self.predicates})
        object.__setattr__(self, "_op_index", {o.name: o for o in self.operators})
        self._check_type_tree()

    def _check_type_tree(self) -> None:
        """Types form a tree: a type that is its own ancestor would make every subtype
        question loop for ever."""
        parents = dict(self.type_parents)
        for start in parents:
            seen = [start]
            current = parents.get(start)
            while current is not None:
                if current in seen:
                    chain = " -> ".join([*seen[seen.index(current):], current])
                    raise InputError(f"signature {self.name!r}: the type hierarchy has a "
                                     f"cycle ({chain}); each type needs one parent chain "
                                     f"ending at {OBJECT_TYPE!r}")
                seen.append(current)
                current = parents.get(current)

    @property
    def types(self) -> tuple[str, ...]:
        return tuple(t for t, _ in self.type_parents)

    def parent(self, type_name: str) -> str | None:
        return dict(self.type_parents).get(type_name)

    def is_subtype(self, sub: str, sup: str) -> bool:
        """True if ``sub`` is ``sup`` or inherits from it; everything is an ``object``."""
        if sup == OBJECT_TYPE:
            return True
        parents = dict(self.type_parents)
        current: str | None = sub
        while current is not None:
            if current == sup:
                return True
            current = parents.get(current)
        return False

    def predicate(self, name: str) -> Predicate:
        try:
            return self._pred_index[name]
        except KeyError:
            known = sorted(self._pred_index)
            raise UnknownName(f"unknown predicate {name!r}; known: {known}") from None

    def operator(self, name: str) -> OperatorSignature:
        try:
            return self._op_index[name]
        except KeyError:
            known = sorted(self._op_index)
            raise UnknownName(f"unknown operator {name!r}; known: {known}") from None

    def has_predicate(self, name: str) -> bool:
        return name in self._pred_index


@dataclass(frozen=True)
class Universe:
    """The objects of one world, with typed look-up for grounding and binding."""

    signature: Signature
    objects: tuple[Object, ...]
    _by_name: Mapping[str, Object] = field(init=False, repr=False, compare=False, hash=False)
    # typing answers, asked for every binding a learner tries: memoised per universe
    _fits: dict[tuple[str, str], bool] = field(init=False, repr=False, compare=False,
                                               hash=False)
    _of_type: dict[str, tuple[str, ...]] = field(init=False, repr=False, compare=False,
                                                 hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_name", {o.name: o for o in self.objects})
        object.__setattr__(self, "_fits", {})
        object.__setattr__(self, "_of_type", {})

    def __iter__(self) -> Iterator[Object]:
        return iter(self.objects)

    def get(self, name: str) -> Object:
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownName(f"unknown object {name!r}") from None

    def has(self, name: str) -> bool:
        return name in self._by_name

    def of_type(self, type_name: str) -> tuple[str, ...]:
        found = self._of_type.get(type_name)
        if found is None:
            found = tuple(
                o.name for o in self.objects if self.signature.is_subtype(o.type, type_name)
            )
            self._of_type[type_name] = found
        return found

    def fits(self, name: str, type_name: str) -> bool:
        """Whether object ``name`` may bind a parameter of ``type_name`` (PDDL typing)."""
        key = (name, type_name)
        answer = self._fits.get(key)
        if answer is None:
            answer = self.signature.is_subtype(self.get(name).type, type_name)
            self._fits[key] = answer
        return answer

    def groundings(self, operator: OperatorSignature) -> list[GroundAction]:
        """Every type-consistent grounding of ``operator``."""
        combos: list[tuple[str, ...]] = [()]
        for _, type_name in operator.parameters:
            combos = [c + (o,) for c in combos for o in self.of_type(type_name)]
        return [GroundAction(operator.name, c) for c in combos]
