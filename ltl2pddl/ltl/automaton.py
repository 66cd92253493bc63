"""Deterministic complete automata for instructions, built with Spot, over our atoms.

Word convention (the PDDL compilation relies on it)
---------------------------------------------------
A trace of world states ``s0, s1, ..., sn`` (``n >= 0``: the initial state, then the state after
each action) is read as the word ``L(s0) L(s1) ... L(sn)``, where ``L(s)`` is the set of atoms
true in ``s``. The automaton starts in :attr:`Automaton.initial` *before* reading anything, reads
``L(s0)`` first, then the label of every successor state::

    q0 = initial,  q1 = step(q0, L(s0)),  ...,  q(n+1) = step(qn, L(sn))

and the trace satisfies the instruction iff ``q(n+1)`` is accepting. So a compiled planning task
must advance the automaton on the initial state's label before the first action, and once after
every action; the acceptance of ``initial`` itself is never consulted (a trace has at least one
state, so the word is never empty).

``"cosafe"``: the trace is a finite prefix of an infinite behaviour, and it satisfies the
formula when every continuation does (a "good prefix"). The accepting states are exactly those
from which the Büchi automaton accepts every infinite word, merged into one absorbing state, so
"reached an accepting state once" and "is in an accepting state at the end" coincide.

``"ltlf"``: the trace itself is the finite word of LTLf, positions ``0..n`` being ``s0..sn``.

Guards are exact DNFs over atoms: a tuple of conjunctions, each a tuple of ``(atom, polarity)``
literals; ``()`` is false and ``((),)`` is true. A label satisfies a literal ``(a, True)`` when it
contains ``a`` (closed world). Between two states there is at most one edge.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from ltl2pddl.core.symbols import Atom, Universe
from ltl2pddl.errors import EngineError, InputError, expect_float, expect_type
from ltl2pddl.io.atoms import AtomError, check_atom
from ltl2pddl.ltl.formula import (
    Formula,
    NotCoSafeError,
    Semantics,
    _parse_formula,
    _spot,
    check_cosafe,
    check_semantics,
    check_tree,
)
from ltl2pddl.ltl.spot_translate import TRANSLATE_SECONDS, translate

Conjunction = tuple[tuple[Atom, bool], ...]
Guard = tuple[Conjunction, ...]
Edge = tuple[int, Guard, int]
Label = frozenset[Atom]

GUARD_TRUE: Guard = ((),)
GUARD_FALSE: Guard = ()
MAX_LETTER_ATOMS = 16


def guard_holds(guard: Guard, label: Label) -> bool:
    return any(all((atom in label) == polarity for atom, polarity in c) for c in guard)


def format_guard(guard: Guard) -> str:
    """``Visited(r4) & !Visited(r6) | HasKey(red)``, in the formula syntax."""
    if not guard:
        return "false"

    def literal(atom: Atom, polarity: bool) -> str:
        text = f"{atom.predicate}({','.join(atom.args)})" if atom.args else atom.predicate
        return text if polarity else "!" + text

    cubes = [" & ".join(literal(a, p) for a, p in c) or "true" for c in guard]
    return " | ".join(cubes)


def letters(atoms: Iterable[Atom]) -> list[Label]:
    """Every label over ``atoms`` (all subsets): the alphabet of an exact product search."""
    pool = sorted(set(atoms))
    if len(pool) > MAX_LETTER_ATOMS:
        raise InputError(
            f"{len(pool)} atoms give 2^{len(pool)} letters; exact product search is limited "
            f"to {MAX_LETTER_ATOMS} atoms"
        )
    return [
        frozenset(a for a, bit in zip(pool, bits, strict=True) if bit)
        for bits in itertools.product((False, True), repeat=len(pool))
    ]


@dataclass(frozen=True)
class Automaton:
    """A deterministic complete automaton over labels; see the module docstring for the word
    convention (``initial`` reads the label of the trace's first state)."""

    states: tuple[int, ...]
    initial: int
    accepting: frozenset[int]
    edges: tuple[Edge, ...]
    semantics: Semantics
    formula: str = ""
    _out: Mapping[int, tuple[tuple[Guard, int], ...]] = field(
        init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        known = set(self.states)
        if self.initial not in known:
            raise InputError(f"initial state {self.initial} is not among the states")
        if not self.accepting <= known:
            raise InputError(f"accepting states {sorted(self.accepting - known)} are unknown")
        out: dict[int, list[tuple[Guard, int]]] = {q: [] for q in self.states}
        for src, guard, dst in self.edges:
            if src not in known or dst not in known:
                raise InputError(f"edge {src} -> {dst} mentions an unknown state")
            out[src].append((guard, dst))
        if self.semantics == "cosafe":
            leaks = [
                (s, d) for s, _, d in self.edges if s in self.accepting and d not in self.accepting
            ]
            if leaks:
                raise InputError(f"co-safe accepting states must be absorbing; edges {leaks}")
        object.__setattr__(self, "_out", {q: tuple(es) for q, es in out.items()})

    @property
    def atoms(self) -> frozenset[Atom]:
        """The atoms the guards mention (the formula may mention more, e.g. in ``a | !a``)."""
        return frozenset(a for _, g, _ in self.edges for c in g for a, _ in c)

    def step(self, state: int, label: Label) -> int:
        """The successor on ``label``; exactly one edge matches, or the automaton is broken."""
        targets = [dst for guard, dst in self._out[state] if guard_holds(guard, label)]
        if len(targets) != 1:
            raise AssertionError(
                f"state {state} has {len(targets)} edges for {sorted(map(str, label))}; "
                "the automaton should be deterministic and complete"
            )
        return targets[0]

    def run(self, labels: Sequence[Label], start: int | None = None) -> list[int]:
        """States visited while reading ``labels`` from ``start`` (default: the initial state);
        ``len(labels) + 1`` entries, the first being ``start``."""
        state = self.initial if start is None else start
        visited = [state]
        for label in labels:
            state = self.step(state, label)
            visited.append(state)
        return visited

    def accepts(self, labels: Sequence[Label]) -> bool:
        """Does the trace whose states have these labels, in order, satisfy the formula?"""
        if not labels:
            raise InputError(
                "a trace has at least one state: pass the label of the initial state first"
            )
        return self.run(labels)[-1] in self.accepting

    def __str__(self) -> str:
        head = f"automaton ({self.semantics})"
        if self.formula:
            head += f" for {self.formula}"
        lines = [
            f"{head}: {len(self.states)} states, initial {self.initial}, "
            f"accepting {{{', '.join(map(str, sorted(self.accepting)))}}}"
        ]
        for src, guard, dst in self.edges:
            lines.append(f"  {src} -[{format_guard(guard)}]-> {dst}")
        return "\n".join(lines)


def counterexample(
    a: Automaton,
    b: Automaton,
    atoms: Iterable[Atom] | None = None,
    relation: Literal["equivalent", "subset"] = "equivalent",
) -> list[Label] | None:
    """A shortest non-empty word on which ``a`` and ``b`` disagree, or ``None``: exact.

    Breadth-first search over the product, reading every label over ``atoms`` (default: the
    atoms of both). ``relation="subset"`` only reports words that ``a`` accepts and ``b`` not.
    Both use the same word convention, so acceptance is compared after each letter; the empty
    word is no trace and is never compared.
    """
    alphabet = letters(a.atoms | b.atoms | frozenset(atoms or ()))
    start = (a.initial, b.initial)
    parent: dict[tuple[int, int], tuple[tuple[int, int], Label] | None] = {start: None}
    queue = deque([start])
    while queue:
        pair = queue.popleft()
        for label in alphabet:
            nxt = (a.step(pair[0], label), b.step(pair[1], label))
            in_a, in_b = nxt[0] in a.accepting, nxt[1] in b.accepting
            if in_a != in_b and (relation == "equivalent" or in_a):
                word = [label]
                back = parent[pair]
                while back is not None:
                    word.append(back[1])
                    back = parent[back[0]]
                return word[::-1]
            if nxt not in parent:
                parent[nxt] = (pair, label)
                queue.append(nxt)
    return None


# --------------------------------------------------------------------------------------------
# From Spot


def ltl_to_automaton(
    formula: Formula | str,
    semantics: Semantics = "cosafe",
    universe: Universe | None = None,
    seconds: float | None = None,
) -> Automaton:
    """The minimal deterministic complete automaton of ``formula`` under ``semantics``.

    Under ``"cosafe"`` a formula that is not co-safe raises :class:`NotCoSafeError`; one
    whose automaton is too large to plan with raises ``spot_translate.AutomatonTooLarge``.
    With a ``universe`` the formula's atoms are checked against it, whether it comes as
    text or as a :class:`Formula` built in code (which is also checked for the depth the
    parser would have refused, see ``check_tree``). ``seconds`` bounds Spot's translation
    (at most ``spot_translate.TRANSLATE_SECONDS``, the default): a caller with a deadline
    for the whole task (``ltl2pddl solve --timeout``) passes what is left of it.
    """
    expect_type(formula, (Formula, str), "ltl_to_automaton: formula", "a Formula or a str")
    semantics = check_semantics(semantics, "ltl_to_automaton: semantics")
    expect_type(universe, (Universe, type(None)), "ltl_to_automaton: universe",
                "a Universe or None")
    if isinstance(formula, str):
        formula = _parse_formula(formula, universe, semantics=None)
    else:
        check_tree(formula, "ltl_to_automaton: formula")
        if universe is not None:
            for atom in sorted(formula.atoms()):
                try:
                    check_atom(atom, universe)
                except AtomError as error:
                    raise type(error)(f"ltl_to_automaton: formula: {atom}: {error}") from None
    if semantics == "cosafe":
        check_cosafe(formula)
    if seconds is not None:
        seconds = expect_float(seconds, "ltl_to_automaton: seconds", above=0)
    return _ltl_to_automaton(formula, semantics, seconds)


def _ltl_to_automaton(formula: Formula, semantics: Semantics,
                      seconds: float | None = None) -> Automaton:
    """:func:`ltl_to_automaton` after its argument checks, for the callers that hold a
    checked formula already (``instruction_automaton``, for ``solve`` and
    ``compile_instruction``): a tree that ``parse_formula`` built or ``check_tree``
    passed, co-safe under ``"cosafe"``, ``semantics`` ``"cosafe"`` or ``"ltlf"``, and
    ``seconds`` None or above 0. Checking them again here would repeat the door's work
    (the co-safety check may ask Spot) on every automaton of one instruction."""
    names = formula.propositions()
    text = formula.to_spot_string()
    limit = TRANSLATE_SECONDS if seconds is None else min(TRANSLATE_SECONDS, seconds)
    return translate(text, semantics,
                     lambda aut: _from_spot(aut, names, semantics, text, str(formula)),
                     seconds=limit)


def _from_spot(aut: Any, names: Mapping[str, Atom], semantics: Semantics, text: str,
               formula: str) -> Automaton:
    """Our minimal automaton of Spot's ``aut`` (run in Spot's child: see ``translate``)."""
    spot = _spot()
    if not spot.is_deterministic(aut):
        raise EngineError(f"Spot gave a nondeterministic automaton for {text!r}")
    if not (aut.acc().is_buchi() and aut.prop_state_acc().is_true()):
        raise EngineError(f"Spot gave acceptance {aut.acc()} for {text!r}; expected Büchi")
    graph = _SpotGraph(aut, names)
    if semantics == "cosafe":
        accepting = _universal_states(graph.out, graph.marked)
        return graph.minimal_automaton(accepting, semantics, formula)
    # The acceptance of the initial state is never consulted (no trace is empty), so read from
    # a fresh copy of it and let that copy be accepting if this gives fewer states: `G a` then
    # needs 2 states instead of 3. (Not for co-safe: there accepting states must be absorbing.)
    fresh = graph.fresh_initial()
    variants = [
        graph.minimal_automaton(graph.marked - {fresh}, semantics, formula),
        graph.minimal_automaton(graph.marked | {fresh}, semantics, formula),
    ]
    return min(variants, key=lambda automaton: len(automaton.states))


class _SpotGraph:
    """A Spot automaton as explicit BDD-labelled edges, completed with a rejecting sink."""

    def __init__(self, aut: Any, names: Mapping[str, Atom]) -> None:
        import buddy  # ships with spottl

        self.buddy = buddy
        self.spot = _spot()
        self.bdd_dict = aut.get_dict()
        self.atom_of_var: dict[int, Atom] = {}
        self.var_of_atom: dict[Atom, int] = {}
        for ap in aut.ap():
            var = self.bdd_dict.varnum(ap)
            atom = names[str(ap)]
            self.atom_of_var[var] = atom
            self.var_of_atom[atom] = var
        n = aut.num_states()
        self.initial: int = aut.get_init_state_number()
        self.marked = {q for q in range(n) if aut.state_is_accepting(q)}
        self.out: list[dict[int, Any]] = [{} for _ in range(n)]
        for edge in aut.edges():
            if edge.cond != buddy.bddfalse:
                prev = self.out[edge.src].get(edge.dst, buddy.bddfalse)
                self.out[edge.src][edge.dst] = prev | edge.cond
        sink: int | None = None
        for q in range(n):
            covered = buddy.bddfalse
            for guard in self.out[q].values():
                if (covered & guard) != buddy.bddfalse:
                    raise EngineError(f"state {q} of Spot's automaton is not deterministic")
                covered = covered | guard
            if covered != buddy.bddtrue:
                if sink is None:
                    sink = len(self.out)
                    self.out.append({})
                self.out[q][sink] = -covered
        if sink is not None:
            self.out[sink][sink] = buddy.bddtrue

    def fresh_initial(self) -> int:
        """Start from a new state with the initial state's edges and no incoming edge."""
        fresh = len(self.out)
        self.out.append(dict(self.out[self.initial]))
        self.initial = fresh
        return fresh

    def minimal_automaton(self, accepting: set[int], semantics: Semantics, text: str) -> Automaton:
        """Moore-minimise the part reachable from the initial state, number states breadth-first
        from the initial one, and turn guards into DNFs over atoms."""
        reachable = _breadth_first(self.initial, lambda q: sorted(self.out[q]))
        block = self._moore_blocks(reachable, accepting)
        order, representative = self._block_order(reachable, block)
        position = {b: k for k, b in enumerate(order)}
        number = {q: position[block[q]] for q in reachable}
        edges: list[Edge] = []
        for b in order:
            merged = self._guards_by(representative[b], number)
            for target in sorted(merged):
                edges.append((position[b], self._dnf(merged[target]), target))
        return Automaton(
            states=tuple(range(len(order))),
            initial=0,
            accepting=frozenset(number[q] for q in reachable if q in accepting),
            edges=tuple(edges),
            semantics=semantics,
            formula=text,
        )

    def _guards_by(self, q: int, key: Mapping[int, int]) -> dict[int, Any]:
        """The guards of ``q``'s edges, or-ed together per ``key`` of their targets."""
        merged: dict[int, Any] = {}
        for dst, guard in self.out[q].items():
            merged[key[dst]] = merged.get(key[dst], self.buddy.bddfalse) | guard
        return merged

    def _moore_blocks(self, reachable: Sequence[int], accepting: set[int]) -> dict[int, int]:
        """Moore's refinement: states share a block while they agree on acceptance and on the
        guard into every block; refine until no block splits."""
        block = {q: int(q not in accepting) for q in reachable}
        while True:
            signature: dict[int, tuple[int, tuple[tuple[int, int], ...]]] = {}
            for q in reachable:
                guards = self._guards_by(q, block)
                signature[q] = (block[q], tuple(sorted((b, g.id()) for b, g in guards.items())))
            numbering: dict[tuple[int, tuple[tuple[int, int], ...]], int] = {}
            refined = {q: numbering.setdefault(signature[q], len(numbering)) for q in reachable}
            if len(numbering) == len(set(block.values())):
                return refined
            block = refined

    def _block_order(
        self, reachable: Sequence[int], block: Mapping[int, int]
    ) -> tuple[list[int], dict[int, int]]:
        """The blocks breadth-first from the initial state's, each represented by its first
        reachable state, so that equal automata get equal numberings."""
        representative: dict[int, int] = {}
        for q in reachable:
            representative.setdefault(block[q], q)
        order = _breadth_first(
            block[self.initial],
            lambda b: [block[dst] for dst in sorted(self.out[representative[b]])],
        )
        return order, representative

    def _dnf(self, bdd: Any) -> Guard:
        """An irredundant sum of products (Minato's ISOP), checked to be the same function."""
        buddy = self.buddy
        if bdd == buddy.bddtrue:
            return GUARD_TRUE
        if bdd == buddy.bddfalse:
            return GUARD_FALSE
        cubes: list[Conjunction] = []
        isop = self.spot.minato_isop(bdd)
        cube = isop.next()
        while cube != buddy.bddfalse:
            literals: list[tuple[Atom, bool]] = []
            while cube != buddy.bddtrue:
                var, high = buddy.bdd_var(cube), buddy.bdd_high(cube)
                positive = high != buddy.bddfalse
                literals.append((self.atom_of_var[var], positive))
                cube = high if positive else buddy.bdd_low(cube)
            cubes.append(tuple(sorted(literals)))
            cube = isop.next()
        guard = tuple(sorted(cubes))
        if self._bdd(guard) != bdd:
            raise EngineError("DNF conversion of a Spot edge label is not exact")
        return guard

    def _bdd(self, guard: Guard) -> Any:
        buddy = self.buddy
        result = buddy.bddfalse
        for c in guard:
            term = buddy.bddtrue
            for atom, polarity in c:
                var = self.var_of_atom[atom]
                term = term & (buddy.bdd_ithvar(var) if polarity else buddy.bdd_nithvar(var))
            result = result | term
        return result


def _breadth_first(start: int, successors: Callable[[int], Iterable[int]]) -> list[int]:
    """The nodes reachable from ``start``, breadth-first, successors taken in the given order."""
    order = [start]
    seen = {start}
    for node in order:
        for nxt in successors(node):
            if nxt not in seen:
                seen.add(nxt)
                order.append(nxt)
    return order


def _universal_states(out: Sequence[Mapping[int, Any]], marked: set[int]) -> set[int]:
    """States of a complete deterministic Büchi automaton from which every word is accepted.

    A state rejects some infinite word iff it can reach a cycle of unmarked states (every edge
    has a non-empty label, so any path is the run of some word). Good prefixes of a co-safe
    formula are exactly the words that lead into these states.
    """
    n = len(out)
    unmarked = [q for q in range(n) if q not in marked]
    on_cycle = set()
    for q in unmarked:
        stack, seen = [d for d in out[q] if d not in marked], set()
        while stack:
            d = stack.pop()
            if d == q:
                on_cycle.add(q)
                break
            if d in seen:
                continue
            seen.add(d)
            stack.extend(e for e in out[d] if e not in marked)
    reverse: dict[int, set[int]] = {q: set() for q in range(n)}
    for src in range(n):
        for dst in out[src]:
            reverse[dst].add(src)
    rejecting, queue = set(on_cycle), deque(on_cycle)
    while queue:
        for src in reverse[queue.popleft()]:
            if src not in rejecting:
                rejecting.add(src)
                queue.append(src)
    return set(range(n)) - rejecting


__all__ = [
    "GUARD_FALSE",
    "GUARD_TRUE",
    "Automaton",
    "Conjunction",
    "Edge",
    "Guard",
    "Label",
    "NotCoSafeError",
    "counterexample",
    "format_guard",
    "guard_holds",
    "letters",
    "ltl_to_automaton",
]
