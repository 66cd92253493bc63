"""A conjunction of instructions as automata run side by side.

The deterministic automaton of ``F p1 & ... & F pn`` has ``2^n`` states: it remembers
which eventualities have happened. Run one small automaton per top-level conjunct
instead, all reading the same labels, and accept when all of them accept: the
compiled product then grows with the sum of their sizes, not the product
(``compile_product`` writes one set of automaton fluents and sync actions per
conjunct). This is exact for co-safe conjunctions: their accepting states are
absorbing, so a prefix that has satisfied one conjunct keeps it satisfied while the
others catch up, and a state of the joint run can still accept iff each component's
state can. It is exact for LTLf conjunctions too (a problem's PDDL3 constraints, one
automaton per constraint): a finite trace satisfies the conjunction iff every
component's automaton accepts after its last label, which is what the joint run
checks at the end; there, a joint state whose components can each still accept may not
reach a state where all accept at once, so ``live`` over-approximates, which pruning
allows (it only leaves out states that can never accept).

``ConjunctionAutomaton`` offers what the rest of the pipeline asks of an automaton
(``initial``, ``accepting``, ``step``; replay, BFS, value iteration and replanning use
only those and ``live_states``) over joint states coded as ints, mixed radix over the
components' states. Its ``accepting`` and ``live`` sets are computed from the
components on demand, never listed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence, Set
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import InputError, expect_float, expect_type
from ltl2pddl.ltl.automaton import Automaton, Guard, _ltl_to_automaton
from ltl2pddl.ltl.formula import (
    And,
    Formula,
    Semantics,
    check_cosafe,
    check_semantics,
    check_tree,
)

if TYPE_CHECKING:
    from ltl2pddl.ltl.progression import ProgressionAutomaton

ENCODINGS = ("auto", "single", "parallel", "linear")
"""How an instruction's automaton goes into the product: ``single`` (one deterministic
automaton, minimal), ``parallel`` (one per top-level conjunct, run side by side),
``linear`` (the formula's alternating automaton, ``ltl2pddl.compile.linear``: size linear
in the formula, no Spot) or ``auto`` (``choose_encoding``)."""

SPOT_ATOMS = 10
"""``auto`` asks Spot for a formula (or a conjunct) of at most this many distinct atoms:
Spot's translation grows with them (12 ordered visits 0.09 s, 16 took 1.9 s, 32 did not
finish in 60 s), while the linear encoding needs no translation at all."""

WITNESS_FROM = 5
"""``auto`` compiles a formula of ``F``, ``&``, ``|`` and literals (``ltl.terms``) with
at least this many distinct atoms by witnesses (the linear encoding's route for them, no
Spot), and so a conjunction whose conjuncts of that kind have as many: on Room, 8
conjuncts solve in 0.6 s against 1.3 s side by side, 32 ordered visits
in 1.2 s against 7.3 s on the chain automaton (``examples/encodings.py``). Below it
Spot's minimal automaton is tiny, and its fewer fluents guide a planner best."""

PARALLEL_FROM = 32
"""``auto`` leaves the single automaton when the product of the conjuncts' automata's
sizes, the most the single automaton could have, reaches this (for the linear encoding,
or the conjuncts side by side where only Spot reads the formula): below it the single
automaton is small anyway, and minimal."""


class _JointStates(Set[int]):
    """Joint states whose every component lies in its own set: a set computed from the
    components, so that membership costs one decode and nothing is enumerated unless
    iterated."""

    def __init__(self, automaton: ConjunctionAutomaton, parts: Sequence[Set[int]]):
        self._automaton = automaton
        self._parts = tuple(parts)

    def __contains__(self, state: object) -> bool:
        if not isinstance(state, int) or not 0 <= state < self._automaton.size:
            return False
        return all(q in part for q, part in zip(self._automaton.decode(state), self._parts,
                                               strict=True))

    def __iter__(self) -> Iterator[int]:
        for combination in itertools.product(*(sorted(p) for p in self._parts)):
            yield self._automaton.encode(combination)

    def __len__(self) -> int:
        return math.prod(len(p) for p in self._parts)


@dataclass(frozen=True)
class ConjunctionAutomaton:
    """Automata of one semantics, one per conjunct, reading the same labels; see the
    module doc."""

    components: tuple[Automaton, ...]
    formula: str = ""
    _radices: tuple[int, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.components) < 2:
            raise InputError("a conjunction of automata needs at least two components")
        if len({automaton.semantics for automaton in self.components}) != 1:
            raise InputError("automata run side by side must read their formulas under one "
                             "semantics (co-safe or LTLf)")
        for automaton in self.components:
            if tuple(automaton.states) != tuple(range(len(automaton.states))):
                raise InputError("component automata must number their states 0..n-1")
        object.__setattr__(self, "_radices", tuple(len(a.states) for a in self.components))

    @property
    def size(self) -> int:
        """Joint states: the product of the components' sizes."""
        return math.prod(self._radices)

    @property
    def states(self) -> range:
        return range(self.size)

    @property
    def semantics(self) -> Semantics:
        return self.components[0].semantics

    def encode(self, states: Sequence[int]) -> int:
        code = 0
        for q, radix in zip(states, self._radices, strict=True):
            code = code * radix + q
        return code

    def decode(self, state: int) -> tuple[int, ...]:
        out = []
        for radix in reversed(self._radices):
            state, q = divmod(state, radix)
            out.append(q)
        return tuple(reversed(out))

    @property
    def initial(self) -> int:
        return self.encode([a.initial for a in self.components])

    @property
    def accepting(self) -> Set[int]:
        return _JointStates(self, [a.accepting for a in self.components])

    @property
    def live(self) -> Set[int]:
        """Joint states from which all components can still accept (each one can: see
        the module doc)."""
        from ltl2pddl.ltl.liveness import live_states

        return _JointStates(self, [live_states(a) for a in self.components])

    def step(self, state: int, label: frozenset[Atom]) -> int:
        return self.encode([a.step(q, label)
                            for a, q in zip(self.components, self.decode(state), strict=True)])

    @property
    def edges(self) -> tuple[tuple[int, Guard, int], ...]:
        """The joint automaton's edges, enumerated: as many as the single automaton's, so
        only for small conjunctions (checks and tests); planning never lists them."""
        out = []
        for states in itertools.product(*(a.states for a in self.components)):
            choices = [[(guard, dst) for s, guard, dst in a.edges if s == q]
                       for a, q in zip(self.components, states, strict=True)]
            for picked in itertools.product(*choices):
                guard = _conjoin([g for g, _ in picked])
                if guard:
                    out.append((self.encode(states), guard, self.encode([d for _, d in picked])))
        return tuple(out)

    def describe(self, state: int) -> str:
        """A joint state for people: the components' states, ``(q0,q2,q1)``."""
        return "(" + ",".join(f"q{q}" for q in self.decode(state)) + ")"


def _conjoin(guards: Sequence[Guard]) -> Guard:
    """The DNF of the guards' conjunction, without contradictory terms."""
    terms: list[tuple[tuple[Atom, bool], ...]] = []
    for combination in itertools.product(*guards):
        literals: dict[Atom, bool] = {}
        consistent = True
        for term in combination:
            for atom, positive in term:
                if literals.setdefault(atom, positive) != positive:
                    consistent = False
        if consistent:
            terms.append(tuple(sorted(literals.items(), key=lambda lit: (str(lit[0]), lit[1]))))
    return tuple(terms)


def conjuncts(formula: Formula) -> tuple[Formula, ...]:
    """The distinct top-level conjuncts of ``formula`` (itself alone if it is no
    conjunction), in their first order: a conjunct said twice runs once."""
    if isinstance(formula, And):
        return tuple(dict.fromkeys(
            part for operand in formula.operands for part in conjuncts(operand)))
    return (formula,)


def _needs_linear(formula: Formula, parts: Sequence[Formula], semantics: Semantics) -> bool:
    """Too many atoms for Spot, and the linear encoding reads the formula."""
    if len(formula.atoms()) <= SPOT_ATOMS:
        return False
    if len(parts) >= 2 and all(len(p.atoms()) <= SPOT_ATOMS for p in parts):
        return False  # each conjunct small for Spot: their sizes decide
    return _linear_reads(formula, semantics)  # else Spot's automaton is the one route


def _witnessed(formula: Formula, semantics: Semantics) -> bool:
    """Enough atoms under witnesses: a formula the witness encoding takes whole, or a
    conjunction whose conjuncts in its fragment do (the others get the staged encoding,
    ``compile.linear``)."""
    from ltl2pddl.ltl.formula import conj
    from ltl2pddl.ltl.progression import check_linear
    from ltl2pddl.ltl.terms import expands_within, in_fragment, witness_budget

    if len(formula.atoms()) < WITNESS_FROM:
        return False
    try:
        normal = check_linear(formula, semantics)
    except InputError:
        return False
    easy = normal if in_fragment(normal) else conj(
        *(c for c in conjuncts(normal) if in_fragment(c)))
    return len(easy.atoms()) >= WITNESS_FROM and expands_within(easy, witness_budget(easy))


def check_encoding(encoding: str) -> None:
    """``encoding`` is one of ``ENCODINGS``, or the error names it and them."""
    if encoding not in ENCODINGS:
        raise InputError(f"unknown encoding {encoding!r}; use one of {', '.join(ENCODINGS)}")


def instruction_automaton(
    formula: Formula, semantics: Semantics = "cosafe", encoding: str = "auto",
    seconds: float | None = None,
) -> Automaton | ConjunctionAutomaton | ProgressionAutomaton:
    """The automaton an instruction is compiled with, by ``encoding`` (see ``ENCODINGS``).

    ``parallel`` needs a conjunction; ``linear`` a formula the alternating automaton reads
    (``progression.check_linear``). ``auto`` decides before calling Spot: the linear
    encoding for a formula of ``F``, ``&``, ``|`` and literals with ``WITNESS_FROM`` atoms
    or more (it gets witnesses, ``compile.witness``), and for any formula with more than
    ``SPOT_ATOMS`` atoms (unless it is a conjunction of small conjuncts), Spot's single
    automaton otherwise, unless the formula is a conjunction whose components' sizes
    multiply to ``PARALLEL_FROM`` or more: then the linear encoding where it reads the
    formula, the components side by side where only Spot does (the ``bench formulas``
    ``mixed`` family, n = 8: A* searched 0.02 s on the linear encoding, 0.08 s on the
    single automaton and 0.44 s side by side). Ordered visits (``F(a & F(b & F c))``) get
    their chain automaton (``chains.chain_automaton``) under ``single`` and ``auto``,
    never Spot.
    ``seconds`` bounds each of Spot's translations.

    Checked here, as the documented Python entry: ``formula`` a ``Formula`` (co-safe under
    ``"cosafe"``), ``semantics``, ``encoding`` and ``seconds``; ``solve`` and
    ``compile_instruction``, which check them at their own door, call
    ``_instruction_automaton``."""
    expect_type(formula, Formula, "instruction_automaton: formula",
                "a Formula (parse_formula makes one from text)")
    semantics = check_semantics(semantics, "instruction_automaton: semantics")
    check_tree(formula, "instruction_automaton: formula")
    if semantics == "cosafe":
        check_cosafe(formula)
    check_encoding(encoding)
    if seconds is not None:
        seconds = expect_float(seconds, "instruction_automaton: seconds", above=0)
    return _instruction_automaton(formula, semantics, encoding, seconds)


def _instruction_automaton(
    formula: Formula, semantics: Semantics, encoding: str, seconds: float | None,
) -> Automaton | ConjunctionAutomaton | ProgressionAutomaton:
    """:func:`instruction_automaton` after its checks, for callers that made them (the
    command line, ``compile_instruction``): a formula as ``parse_formula`` returns it
    (co-safe under ``"cosafe"``), a known ``semantics`` and ``encoding``, ``seconds`` None
    or above 0. ``solve`` used to check one formula's semantics four times and its co-safety
    twice on the way here."""
    from ltl2pddl.ltl.chains import chain_automaton
    from ltl2pddl.ltl.progression import ProgressionAutomaton

    parts = conjuncts(formula)
    if encoding == "linear":
        return ProgressionAutomaton(formula, semantics)
    if encoding == "auto" and _witnessed(formula, semantics):
        return ProgressionAutomaton(formula, semantics)
    chain = chain_automaton(formula, semantics) if encoding in ("auto", "single") else None
    if chain is not None:  # ordered visits: the minimal automaton, built without Spot
        return chain
    if encoding == "auto" and _needs_linear(formula, parts, semantics):
        return ProgressionAutomaton(formula, semantics)
    if encoding == "single" or (encoding == "auto" and len(parts) < 2):
        return _ltl_to_automaton(formula, semantics, seconds)
    if len(parts) < 2:
        raise InputError(
            f"the parallel encoding runs the top-level conjuncts of a formula side by side; "
            f"{formula} has no two distinct ones: use --encoding single")
    if semantics == "cosafe":
        # Each conjunct gets a co-safe automaton of its own, so each must be co-safe: the
        # whole being so does not make every conjunct so (`F a & (G b | F a)`).
        for part in parts:
            check_cosafe(part)
    components = tuple(_ltl_to_automaton(part, semantics, seconds) for part in parts)
    if encoding == "auto" and math.prod(len(a.states) for a in components) < PARALLEL_FROM:
        return _ltl_to_automaton(formula, semantics, seconds)
    if encoding == "auto" and _linear_reads(formula, semantics):
        return ProgressionAutomaton(formula, semantics)
    return ConjunctionAutomaton(components, str(formula))


def _linear_reads(formula: Formula, semantics: Semantics) -> bool:
    """Does the alternating automaton read ``formula`` (co-safe by its syntax)?"""
    from ltl2pddl.ltl.progression import check_linear

    try:
        check_linear(formula, semantics)
    except InputError:
        return False
    return True
