"""An instruction's automaton without Spot: its alternating automaton, read by progression.

Spot's deterministic automaton can be exponential in the formula (``F p1 & ... & F pn``
needs ``2^n`` states), and building it takes time before any plan is sought. The
alternating automaton of a formula (its states are the formula's sub-formulas) is
linear in the formula; ``ltl2pddl.compile.linear`` compiles it into planning directly,
so planning resolves its choices. This module holds what both need:

* ``nnf``: the formula in negation normal form for a semantics, with the operators
  ``true false``, atoms and negated atoms, ``& |``, ``X`` (strong next), ``WX`` (weak
  next, LTLf only), ``U R W M F G``;
* ``transition``: the alternating automaton's transition δ(ψ, σ) of a sub-formula ψ on a
  label σ, in disjunctive normal form over *obligations* ``Obligation(χ, strong)``: "χ
  holds from the next position on", which for a strong obligation needs a next position
  (``X``, ``U``, ``F``, ``M`` leave strong ones; ``WX``, ``R``, ``G``, ``W`` weak ones);
* ``ProgressionAutomaton``: the deterministic automaton the alternating one stands for,
  built lazily from what is read (a state is a set of configurations, each a set of
  obligations, kept minimal), for what needs a step function: replay of a plan, BFS,
  value iteration, replanning.

Word convention as everywhere (``ltl2pddl.ltl.automaton``): the trace ``s0 .. sn`` is read
as ``L(s0) .. L(sn)``, and the trace satisfies the formula iff after ``L(sn)`` some
configuration holds weak obligations only (LTLf: at the end of the trace every pending
``G``, ``R``, ``W`` and weak next is satisfied, every ``X``, ``U``, ``F``, ``M`` is not).
For co-safe LTL the formula must be *syntactically* co-safe in negation normal form (no
``R``, ``W``, ``G``); every obligation is then strong, and a trace is accepted iff some
configuration is empty: the trace satisfies the formula whatever follows. That is the
good-prefix semantics of the single automaton except where an obligation left over is
a tautology about the future (``X p | X !p`` after one state): the single automaton
accepts one state earlier there.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence, Set
from dataclasses import dataclass, field

from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import InputError
from ltl2pddl.ltl.formula import (
    FALSE,
    TRUE,
    Always,
    And,
    Constant,
    Equiv,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Semantics,
    StrongRelease,
    Until,
    WeakNext,
    WeakUntil,
)
from ltl2pddl.ltl.trace import holds_on_trace

Label = frozenset[Atom]


@dataclass(frozen=True, order=True)
class Obligation:
    """``formula`` must hold from the next position on; ``strong``: that position must
    exist (the trace may not end here)."""

    formula: Formula = field(compare=False)
    strong: bool = field(compare=False)
    key: str = field(default="", repr=False)
    """Sort key (the formula's text), so that configurations print and number the same
    in every run."""

    def __post_init__(self) -> None:
        if not self.key:
            object.__setattr__(self, "key", f"{'S' if self.strong else 'W'}:{self.formula}")

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Obligation) and self.key == other.key


Configuration = frozenset[Obligation]
DNF = frozenset[Configuration]
"""A disjunction of configurations, each a conjunction of obligations; ``{∅}`` is true,
``∅`` false."""

DNF_TRUE: DNF = frozenset({frozenset()})
DNF_FALSE: DNF = frozenset()


# ------------------------------------------------------------------------------------------
# Negation normal form


def nnf(formula: Formula, semantics: Semantics) -> Formula:
    """``formula`` with negation on atoms only and no ``->``/``<->``.

    Under co-safe (infinite-word) semantics a weak next is a next. Under LTLf, ``!X a`` is
    ``WX !a`` and ``!WX a`` is ``X !a``. ``<->`` is expanded into two implications, which
    doubles its operands: the one operator whose normal form is not linear."""
    return _nnf(formula, True, semantics)


def _nnf(f: Formula, positive: bool, semantics: Semantics) -> Formula:
    if isinstance(f, Constant):
        return f if positive else Constant(not f.value)
    if isinstance(f, Prop):
        return f if positive else Not(f)
    if isinstance(f, Not):
        return _nnf(f.operand, not positive, semantics)
    if isinstance(f, And | Or):
        parts = tuple(_nnf(g, positive, semantics) for g in f.operands)
        return (And if isinstance(f, And) == positive else Or)(parts)
    if isinstance(f, Implies):
        return _nnf(Or((Not(f.left), f.right)), positive, semantics)
    if isinstance(f, Equiv):
        both = And((Implies(f.left, f.right), Implies(f.right, f.left)))
        return _nnf(both, positive, semantics)
    if isinstance(f, Next | WeakNext):
        inner = _nnf(f.operand, positive, semantics)
        if semantics == "cosafe":  # infinite words: there is always a next position
            return Next(inner)
        return Next(inner) if isinstance(f, Next) == positive else WeakNext(inner)
    if isinstance(f, Eventually | Always):
        inner = _nnf(f.operand, positive, semantics)
        return (Eventually if isinstance(f, Eventually) == positive else Always)(inner)
    if isinstance(f, Until | Release | WeakUntil | StrongRelease):
        left, right = _nnf(f.left, positive, semantics), _nnf(f.right, positive, semantics)
        dual = {Until: Release, Release: Until, WeakUntil: StrongRelease,
                StrongRelease: WeakUntil}
        kind = type(f) if positive else dual[type(f)]
        return kind(left, right)
    raise InputError(f"no negation normal form for {type(f).__name__} nodes")


PROPOSITIONAL_CHECK_ATOMS = 10
"""A propositional part with at most this many atoms is checked for validity (every
assignment, ``2^n``) when the formula is simplified; a larger one is left as it is."""


def simplify(formula: Formula, semantics: Semantics) -> Formula:
    """Cheap rewrites of an NNF formula that the automaton must not miss: constants
    folded, ``&``/``|`` flattened, propositional parts that are valid or unsatisfiable
    made ``true``/``false``, and next distributed out (``X a | X b`` is ``X(a | b)``,
    likewise for ``&`` and weak next). Under co-safe semantics ``X true`` is ``true``: an
    infinite word always has a next position. Without these, a tautology about the next
    position (``X p | X !p``) would be an obligation the linear encoding discharges one
    state later than Spot's automaton, which knows it holds."""
    return _simplify(formula, semantics)


def _simplify(f: Formula, semantics: Semantics) -> Formula:  # noqa: C901 - one case per node
    if isinstance(f, Constant | Prop | Not):
        return f
    if isinstance(f, And | Or):
        unit, zero = (TRUE, FALSE) if isinstance(f, And) else (FALSE, TRUE)
        parts: list[Formula] = []
        for g in (_simplify(g, semantics) for g in f.operands):
            items = g.operands if isinstance(g, And | Or) and type(g) is type(f) else (g,)
            for item in items:
                if item == zero:
                    return zero
                if item != unit and item not in parts:
                    parts.append(item)
        parts = _merge_nexts(parts, type(f), semantics)
        if zero in parts:
            return zero
        parts = [g for g in parts if g != unit]
        if not parts:
            return unit
        joined = parts[0] if len(parts) == 1 else type(f)(tuple(parts))
        return _propositional(joined)
    if isinstance(f, Next | WeakNext):
        inner = _simplify(f.operand, semantics)
        if semantics == "cosafe" and inner == TRUE:
            return TRUE
        if isinstance(f, WeakNext) and inner == TRUE:
            return TRUE
        if isinstance(f, Next) and inner == FALSE:
            return FALSE
        return type(f)(inner)
    if isinstance(f, Eventually | Always):
        inner = _simplify(f.operand, semantics)
        return inner if isinstance(inner, Constant) else type(f)(inner)
    if isinstance(f, Until | WeakUntil | Release | StrongRelease):
        left, right = _simplify(f.left, semantics), _simplify(f.right, semantics)
        if isinstance(f, Until | WeakUntil) and isinstance(right, Constant) and right.value:
            return TRUE
        if isinstance(f, Release | StrongRelease) and right == FALSE:
            return FALSE
        return type(f)(left, right)
    return f


def _merge_nexts(parts: list[Formula], kind: type, semantics: Semantics) -> list[Formula]:
    """``X a | X b`` -> ``X(a | b)`` (and ``&``, and weak next), simplified inside."""
    out: list[Formula] = []
    for nexts in (Next, WeakNext):
        group = [g for g in parts if type(g) is nexts]
        if len(group) > 1:
            inner = kind(tuple(g.operand for g in group if isinstance(g, Next | WeakNext)))
            merged = _simplify(nexts(inner), semantics)
            parts = [g for g in parts if type(g) is not nexts]
            out.append(merged)
    return out + parts if out else parts


def _propositional(f: Formula) -> Formula:
    """``true``/``false`` for a propositional formula valid or unsatisfiable over its few
    atoms; ``f`` otherwise."""
    if any(not isinstance(g, Prop | Not | And | Or | Constant) for g in f.subformulas()):
        return f
    atoms = sorted(f.atoms())
    if len(atoms) > PROPOSITIONAL_CHECK_ATOMS:
        return f
    values = {holds_on_trace(f, [frozenset(a for a, bit in zip(atoms, bits, strict=True)
                                           if bit)])
              for bits in itertools.product((False, True), repeat=len(atoms))}
    return f if len(values) == 2 else (TRUE if values == {True} else FALSE)


def not_syntactically_cosafe(formula: Formula) -> Formula | None:
    """The first part of an NNF formula that keeps it from being syntactically co-safe
    (``R``, ``W``, ``G``, weak next), or None."""
    return next((g for g in formula.subformulas()
                 if isinstance(g, Release | WeakUntil | Always | WeakNext)), None)


def check_linear(formula: Formula, semantics: Semantics) -> Formula:
    """The NNF the linear encoding reads, or a named refusal: under co-safe semantics the
    NNF must be syntactically co-safe (a formula co-safe only semantically, such as
    ``F(a & G b) | F b``, keeps an obligation that never discharges)."""
    normal = simplify(nnf(formula, semantics), semantics)
    if semantics == "cosafe":
        blocker = not_syntactically_cosafe(normal)
        if blocker is not None:
            raise InputError(
                f"the linear encoding reads co-safe formulas that are co-safe by their "
                f"syntax; in negation normal form {formula} has {blocker}, which never "
                f"discharges: use --encoding single (Spot's automaton), or the formula "
                f"under --semantics ltlf")
    return normal


# ------------------------------------------------------------------------------------------
# The alternating automaton's transition


def _and(a: DNF, b: DNF) -> DNF:
    return minimal(frozenset(x | y for x in a for y in b))


def minimal(dnf: Set[Configuration]) -> DNF:
    """Drop every configuration that contains another: it asks for more and gives nothing."""
    ordered = sorted(dnf, key=len)
    kept: list[Configuration] = []
    for c in ordered:
        if not any(k <= c for k in kept):
            kept.append(c)
    return frozenset(kept)


def _pending(formula: Formula, strong: bool) -> DNF:
    return frozenset({frozenset({Obligation(formula, strong)})})


def transition(f: Formula, label: Label) -> DNF:
    """δ(f, label) of an NNF sub-formula (module docstring)."""
    if isinstance(f, Constant):
        return DNF_TRUE if f.value else DNF_FALSE
    if isinstance(f, Prop):
        return DNF_TRUE if f.atom in label else DNF_FALSE
    if isinstance(f, Not):
        assert isinstance(f.operand, Prop), "not in negation normal form"
        return DNF_FALSE if f.operand.atom in label else DNF_TRUE
    if isinstance(f, And):
        result = DNF_TRUE
        for g in f.operands:
            result = _and(result, transition(g, label))
            if not result:
                return DNF_FALSE
        return result
    if isinstance(f, Or):
        return minimal(frozenset().union(*(transition(g, label) for g in f.operands)))
    if isinstance(f, Next):
        return _pending(f.operand, True)
    if isinstance(f, WeakNext):
        return _pending(f.operand, False)
    if isinstance(f, Eventually):
        return minimal(transition(f.operand, label) | _pending(f, True))
    if isinstance(f, Always):
        return _and(transition(f.operand, label), _pending(f, False))
    if isinstance(f, Until | WeakUntil):
        wait = _and(transition(f.left, label), _pending(f, isinstance(f, Until)))
        return minimal(transition(f.right, label) | wait)
    if isinstance(f, Release | StrongRelease):
        hold = minimal(transition(f.left, label) | _pending(f, isinstance(f, StrongRelease)))
        return _and(transition(f.right, label), hold)
    raise InputError(f"{f} is not in negation normal form")


def step_dnf(state: DNF, label: Label) -> DNF:
    """Every configuration's obligations read ``label``: the disjunction, over the
    configurations, of the conjunction of their obligations' transitions."""
    result: set[Configuration] = set()
    for configuration in state:
        reached = DNF_TRUE
        for obligation in sorted(configuration):
            reached = _and(reached, transition(obligation.formula, label))
            if not reached:
                break
        result |= reached
    return minimal(result)


def accepts_here(state: DNF) -> bool:
    """The trace may end here: some configuration holds weak obligations only."""
    return any(all(not o.strong for o in c) for c in state)


def describe_dnf(state: DNF) -> str:
    """``X[F b] & WX[G !c] | X[...]``, for people (X: strong, WX: weak); ``true``/``false``."""
    if not state:
        return "false"
    cubes = []
    for c in sorted(state, key=lambda c: sorted(o.key for o in c)):
        parts = [f"{'X' if o.strong else 'WX'}[{o.formula}]" for o in sorted(c)]
        cubes.append(" & ".join(parts) or "true")
    return " | ".join(cubes)


# ------------------------------------------------------------------------------------------
# The deterministic automaton it stands for, lazily


class _Accepting(Set[int]):
    def __init__(self, automaton: ProgressionAutomaton) -> None:
        self._automaton = automaton

    def __contains__(self, state: object) -> bool:
        return (isinstance(state, int) and 0 <= state < len(self._automaton.dnf_states)
                and accepts_here(self._automaton.dnf_states[state]))

    def __iter__(self) -> Iterator[int]:
        return (q for q in range(len(self._automaton.dnf_states)) if q in self)

    def __len__(self) -> int:
        return sum(1 for _ in self)


class _Live(_Accepting):
    def __contains__(self, state: object) -> bool:
        return (isinstance(state, int) and 0 <= state < len(self._automaton.dnf_states)
                and bool(self._automaton.dnf_states[state]))


class ProgressionAutomaton:
    """The formula's automaton, built as far as it is read (module docstring).

    State 0 is the start, before ``L(s0)``: the obligation that the formula holds at the
    first position. Other states are numbered as they are first reached. ``accepting`` and
    ``live`` are sets computed on demand; ``live`` holds every state with a configuration
    left (an over-approximation of the states that can still accept, which pruning
    allows). It has no listed edges: the linear encoding compiles the formula, not them.
    """

    def __init__(self, formula: Formula, semantics: Semantics = "cosafe") -> None:
        self.formula = formula
        self.semantics: Semantics = semantics
        self.normal = check_linear(formula, semantics)
        self.atoms: frozenset[Atom] = frozenset(self.normal.atoms())
        self.dnf_states: list[DNF] = [_pending(self.normal, True)]
        self._ids: dict[DNF, int] = {self.dnf_states[0]: 0}
        self._steps: dict[tuple[int, Label], int] = {}

    @property
    def initial(self) -> int:
        return 0

    @property
    def accepting(self) -> Set[int]:
        return _Accepting(self)

    @property
    def live(self) -> Set[int]:
        return _Live(self)

    @property
    def states(self) -> range:
        """The states reached so far."""
        return range(len(self.dnf_states))

    @property
    def edges(self) -> Sequence[tuple[int, Sequence[Sequence[tuple[Atom, bool]]], int]]:
        raise InputError("the progression automaton lists no edges; compile it with the "
                         "linear encoding (ltl2pddl.compile.linear)")

    def intern(self, state: DNF) -> int:
        found = self._ids.get(state)
        if found is None:
            found = self._ids[state] = len(self.dnf_states)
            self.dnf_states.append(state)
        return found

    def step(self, state: int, labels: frozenset[Atom]) -> int:
        label = labels & self.atoms
        key = (state, label)
        found = self._steps.get(key)
        if found is None:
            found = self._steps[key] = self.intern(step_dnf(self.dnf_states[state], label))
        return found

    def accepts(self, labels: Sequence[frozenset[Atom]]) -> bool:
        """Whether the trace with these labels satisfies the formula."""
        if not labels:
            raise InputError("a trace has at least one state")
        q = self.initial
        for label in labels:
            q = self.step(q, label)
        return q in self.accepting

    def describe(self, state: int) -> str:
        return describe_dnf(self.dnf_states[state])

    def sub_formulas(self) -> tuple[Formula, ...]:
        """The NNF's distinct sub-formulas, every one after all that contain it."""
        return ordered_subformulas(self.normal)


def ordered_subformulas(formula: Formula) -> tuple[Formula, ...]:
    """Distinct sub-formulas, parents before children (reverse post-order of the DAG)."""
    seen: set[Formula] = set()
    post: list[Formula] = []

    def visit(f: Formula) -> None:
        if f in seen:
            return
        seen.add(f)
        for child in f.children:
            visit(child)
        post.append(f)

    visit(formula)
    return tuple(reversed(post))


def configurations(state: DNF) -> Iterator[tuple[Obligation, ...]]:
    """A state's configurations, each sorted, in a fixed order."""
    return iter(sorted((tuple(sorted(c)) for c in state),
                       key=lambda c: [o.key for o in c]))


__all__ = ["DNF", "Obligation", "ProgressionAutomaton", "accepts_here", "check_linear",
           "configurations", "describe_dnf", "minimal", "nnf", "ordered_subformulas",
           "simplify", "step_dnf", "transition"]
