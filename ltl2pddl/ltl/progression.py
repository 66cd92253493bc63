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


@dataclass(frozen=True)
class Choice:
    """One way to fulfil an obligation now: literals of the current state, sub-formulas
    that must hold now too, and obligations for the next step."""

    literals: tuple[tuple[Atom, bool], ...]
    now: tuple[Formula, ...]
    later: tuple[tuple[Formula, bool], ...]


def _literal(f: Formula) -> tuple[Atom, bool] | None:
    if isinstance(f, Prop):
        return (f.atom, True)
    if isinstance(f, Not) and isinstance(f.operand, Prop):
        return (f.operand.atom, False)
    return None


def _choice(now: tuple[Formula, ...], later: tuple[tuple[Formula, bool], ...] = ()
            ) -> Choice | None:
    """A choice with literal and constant sub-formulas folded in; None if impossible."""
    literals: dict[Atom, bool] = {}
    rest: list[Formula] = []
    for f in now:
        lit = _literal(f)
        if lit is not None:
            if literals.setdefault(lit[0], lit[1]) != lit[1]:
                return None
        elif f == FALSE:
            return None
        elif f != TRUE and f not in rest:
            rest.append(f)
    return Choice(tuple(sorted(literals.items(), key=lambda x: (str(x[0]), x[1]))),
                   tuple(rest), later)


def choices(f: Formula) -> list[Choice]:
    """The alternating automaton's transition of ``f`` as a list of choices."""
    out: list[Choice | None]
    if isinstance(f, Constant):
        out = [_choice(())] if f.value else []
    elif _literal(f) is not None:
        out = [_choice((f,))]
    elif isinstance(f, And):
        out = [_choice(f.operands)]
    elif isinstance(f, Or):
        out = [_choice((g,)) for g in f.operands]
    elif isinstance(f, Next):
        out = [_choice((), ((f.operand, True),))]
    elif isinstance(f, WeakNext):
        out = [_choice((), ((f.operand, False),))]
    elif isinstance(f, Eventually):
        out = [_choice((f.operand,))] + _waits(f)
    elif isinstance(f, Always):
        out = [_choice((f.operand,), ((f, False),))]
    elif isinstance(f, Until | WeakUntil):
        out = [_choice((f.right,)), *_until_waits(f)]
    elif isinstance(f, Release | StrongRelease):
        strong = isinstance(f, StrongRelease)
        out = [_choice((f.right, f.left)), _choice((f.right,), ((f, strong),))]
    else:
        raise InputError(f"{f} is not in negation normal form")
    return [c for c in out if c is not None]


def _waits(f: Eventually) -> list[Choice | None]:
    """Waiting choices of ``F α``: the obligation stays for the next step.

    Where ``α`` is literals and eventualities (``a``, ``a & F β``: every sequence of the
    samplers' families), fulfilling it as soon as its literals hold never hurts: what
    ``F β`` asks from now on, waiting would ask again later. So waiting is offered only
    where a literal of ``α`` is false, one choice per literal: the planner never explores
    the detour of passing a subgoal by."""
    parts = f.operand.operands if isinstance(f.operand, And) else (f.operand,)
    literals = [lit for lit in map(_literal, parts) if lit is not None]
    rest = [g for g in parts if _literal(g) is None]
    if not literals or not all(isinstance(g, Eventually) for g in rest):
        return [_choice((), ((f, True),))]
    return [Choice(((atom, not positive),), (), ((f, True),)) for atom, positive in literals]


def _until_waits(f: Until | WeakUntil) -> list[Choice | None]:
    """Waiting choices of ``α U β`` (``α W β``): ``α`` now, the obligation for the next step.

    As for ``F`` (``_waits``): where ``β`` is literals and eventualities, a trace that
    waits and meets ``β`` later also satisfies ``β``'s eventualities from now, so when
    ``β``'s literals hold, fulfilling is never worse than waiting. Waiting is offered only
    where a literal of ``β`` is false, one choice per literal; the planner does not
    explore both. ``W`` may wait forever without meeting ``β``, so there ``β`` must be
    literals alone: its eventualities would ask what that trace never does."""
    strong = isinstance(f, Until)
    later = ((f, strong),)
    parts = f.right.operands if isinstance(f.right, And) else (f.right,)
    literals = [lit for lit in map(_literal, parts) if lit is not None]
    rest = [g for g in parts if _literal(g) is None]
    if not literals or not all(isinstance(g, Eventually) for g in rest) or (
            rest and not strong):
        return [_choice((f.left,), later)]
    return [_choice((f.left, Prop(atom) if not positive else Not(Prop(atom))), later)
            for atom, positive in literals]


def transition(f: Formula, label: Label) -> DNF:
    """δ(f, label) of an NNF sub-formula: the disjunction of its ``choices`` whose
    literals ``label`` satisfies (the one statement of the transition, which the linear
    encoding compiles as it is)."""
    result: set[Configuration] = set()
    for choice in choices(f):
        if not all((atom in label) == positive for atom, positive in choice.literals):
            continue
        reached: DNF = frozenset({frozenset(Obligation(g, strong) for g, strong in choice.later)})
        for g in choice.now:
            reached = _and(reached, transition(g, label))
            if not reached:
                break
        result |= reached
    return minimal(result)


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
           "Choice", "choices", "simplify", "step_dnf", "transition"]
