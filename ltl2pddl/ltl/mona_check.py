"""An independent check of our LTLf automata: ltlf2dfa + MONA must accept the same words as Spot.

The two pipelines share nothing but our syntax tree. Spot rewrites LTLf into LTL with an
``alive`` proposition, builds a Büchi automaton and cuts it back to finite words; ltlf2dfa
writes the formula as monadic second-order logic over finite strings and MONA compiles that
into a minimal DFA. Agreement on every word (checked exactly, by a breadth-first search over
the product of the two deterministic automata) is strong evidence that the translation, the
atom renaming and our BDD-to-DNF conversion are right.

Lining up the words
-------------------
Our automata read a trace ``s0..sn`` as ``L(s0) ... L(sn)``, from ``initial`` (see
:mod:`ltl2pddl.ltl.automaton`). MONA's DFA for an M2L-Str formula reads one extra letter
first: its state 0 only ever moves, on every letter, to the state that stands for the empty
string (ltlf2dfa's DOT output hides this by starting at state 1). The letters after that are
the positions ``0..n-1`` of the string, each letter giving the bits of the second-order
variables (one per proposition, upper-cased by ltlf2dfa) at that position. So MONA state
``delta(0, any letter)`` corresponds to our ``initial``, and position ``i`` of the LTLf trace is
``L(si)``. We check that state 0 really ignores its letter, drop it, and then compare
acceptance after every non-empty word (the empty word is no trace; MONA and Spot may disagree
on it, which does not matter).

We run MONA ourselves on ltlf2dfa's program instead of calling ``LTLf2DFA.to_dfa()``:
``to_dfa`` writes its program to a fixed file inside the installed package (racy under parallel
tests, and fails on a read-only install), and its DOT output passes guards through sympy's
``simplify``, which is slow; MONA's own transition list is exact and easy to read.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import EngineError
from ltl2pddl.ltl.automaton import Automaton, Conjunction, Label, counterexample, ltl_to_automaton
from ltl2pddl.ltl.formula import (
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
    StrongRelease,
    Until,
    WeakNext,
    WeakUntil,
)

INSTALL_MONA = "apt-get install -y mona"
INSTALL_LTLF2DFA = "pip install ltlf2dfa"


class MonaUnavailable(EngineError):
    """MONA or ltlf2dfa is missing; the message says how to install it."""


def require_mona() -> str:
    """Path of the ``mona`` binary, or an error that says how to get it (tests must not skip)."""
    path = shutil.which("mona")
    if path is None:
        raise MonaUnavailable(
            f"MONA is not installed (no `mona` on PATH); install it with `{INSTALL_MONA}`"
        )
    return path


def _ltlf2dfa() -> Any:
    try:
        import ltlf2dfa.ltlf as ltlf
    except ImportError as error:
        raise MonaUnavailable(
            f"ltlf2dfa is not installed; install it with `{INSTALL_LTLF2DFA}` (and MONA with "
            f"`{INSTALL_MONA}`)"
        ) from error
    return ltlf


@dataclass(frozen=True)
class MonaDfa:
    """MONA's DFA as printed by ``mona -w``: ternary guards (``0``/``1``/``X`` per variable)."""

    variables: tuple[str, ...]
    initial: int
    accepting: frozenset[int]
    transitions: tuple[tuple[int, str, int], ...]

    def successors(self, state: int) -> list[tuple[str, int]]:
        return [(bits, dst) for src, bits, dst in self.transitions if src == state]


_TRANSITION = re.compile(r"^State (\d+): ([01X]*) -> state (\d+)\s*$")


def parse_mona_output(text: str) -> MonaDfa:
    """Read the DFA part of MONA's output (``-w``); counter-examples that follow are ignored."""

    def field(name: str) -> str:
        match = re.search(rf"^{name}:[ \t]*(.*)$", text, re.MULTILINE)
        if match is None:
            raise EngineError(f"MONA output has no {name!r} line:\n{text}")
        return match.group(1)

    variables = tuple(field("DFA for formula with free variables").split())
    initial = int(field("Initial state"))
    accepting = frozenset(int(s) for s in field("Accepting states").split())
    transitions = []
    for line in text.splitlines():
        match = _TRANSITION.match(line)
        if match:
            bits = match.group(2)
            if len(bits) != len(variables):
                raise EngineError(f"guard {bits!r} does not fit variables {variables}")
            transitions.append((int(match.group(1)), bits, int(match.group(3))))
    if not transitions:
        raise EngineError(f"MONA output has no transitions:\n{text}")
    return MonaDfa(variables, initial, accepting, tuple(transitions))


def to_ltlf2dfa(formula: Formula, names: Mapping[Atom, str]) -> Any:
    """The same formula as an ltlf2dfa tree (built directly: its parser's precedence differs)."""
    lt = _ltlf2dfa()

    def build(f: Formula) -> Any:
        if isinstance(f, Constant):
            return lt.LTLfTrue() if f.value else lt.LTLfFalse()
        if isinstance(f, Prop):
            return lt.LTLfAtomic(names[f.atom])
        if isinstance(f, Not):
            return lt.LTLfNot(build(f.operand))
        if isinstance(f, And):
            return lt.LTLfAnd([build(c) for c in f.operands])
        if isinstance(f, Or):
            return lt.LTLfOr([build(c) for c in f.operands])
        if isinstance(f, Implies):
            return lt.LTLfImplies([build(f.left), build(f.right)])
        if isinstance(f, Equiv):
            return lt.LTLfEquivalence([build(f.left), build(f.right)])
        if isinstance(f, Next):
            return lt.LTLfNext(build(f.operand))
        if isinstance(f, WeakNext):
            return lt.LTLfWeakNext(build(f.operand))
        if isinstance(f, Eventually):
            return lt.LTLfEventually(build(f.operand))
        if isinstance(f, Always):
            return lt.LTLfAlways(build(f.operand))
        if isinstance(f, Until):
            return lt.LTLfUntil([build(f.left), build(f.right)])
        if isinstance(f, Release):
            return lt.LTLfRelease([build(f.left), build(f.right)])
        if isinstance(f, WeakUntil):  # a W b = (a U b) | G a
            left, right = build(f.left), build(f.right)
            return lt.LTLfOr([lt.LTLfUntil([left, right]), lt.LTLfAlways(left)])
        if isinstance(f, StrongRelease):  # a M b = b U (a & b)
            left, right = build(f.left), build(f.right)
            return lt.LTLfUntil([right, lt.LTLfAnd([left, right])])
        raise TypeError(f"not a formula node: {f!r}")

    return build(formula)


def mona_program(formula: Formula) -> str:
    """ltlf2dfa's MONA program for the formula, propositions named as in ``propositions()``."""
    _ltlf2dfa()
    from ltlf2dfa.base import MonaProgram

    names = {atom: name for name, atom in formula.propositions().items()}
    return str(MonaProgram(to_ltlf2dfa(formula, names)).mona_program())


def run_mona(program: str, timeout: float = 60.0) -> str:
    """MONA's output for a program, with the flags ltlf2dfa uses (``-q -u -w``)."""
    mona = require_mona()
    with tempfile.TemporaryDirectory(prefix="ltl2pddl-mona-") as tmp:
        path = Path(tmp) / "formula.mona"
        path.write_text(program, encoding="utf-8")
        done = subprocess.run(
            [mona, "-q", "-u", "-w", str(path)],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    if done.returncode != 0 or "Transitions:" not in done.stdout:
        raise EngineError(f"MONA failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
    return done.stdout


def mona_dfa(formula: Formula) -> MonaDfa:
    return parse_mona_output(run_mona(mona_program(formula)))


def mona_automaton(formula: Formula) -> Automaton:
    """MONA's DFA for ``formula`` (LTLf) in our word convention, as an :class:`Automaton`.

    State 0 reads MONA's extra first letter; we check it goes to one state whatever the letter,
    and start there (see the module docstring).
    """
    dfa = mona_dfa(formula)
    atom_of = {name.upper(): atom for name, atom in formula.propositions().items()}
    unknown = [v for v in dfa.variables if v not in atom_of]
    if unknown:
        raise EngineError(f"MONA reports variables {unknown} that the formula does not have")
    starts = {dst for bits, dst in dfa.successors(dfa.initial)}
    if len(starts) != 1:
        raise EngineError(f"MONA's state {dfa.initial} does not ignore its letter: {starts}")
    start = starts.pop()
    number = {start: 0}
    order = [start]
    for state in order:
        for _, dst in dfa.successors(state):
            if dst not in number:
                number[dst] = len(number)
                order.append(dst)
    merged: dict[tuple[int, int], list[Conjunction]] = {}
    for src, bits, dst in dfa.transitions:
        if src in number:
            cube = tuple(
                sorted(
                    (atom_of[var], bit == "1")
                    for var, bit in zip(dfa.variables, bits, strict=True)
                    if bit != "X"
                )
            )
            merged.setdefault((number[src], number[dst]), []).append(cube)
    edges = tuple((s, tuple(sorted(cubes)), d) for (s, d), cubes in sorted(merged.items()))
    return Automaton(
        states=tuple(range(len(order))),
        initial=0,
        accepting=frozenset(number[q] for q in dfa.accepting if q in number),
        edges=edges,
        semantics="ltlf",
        formula=str(formula),
    )


@dataclass(frozen=True)
class CrossCheck:
    """The outcome for one formula: ``counterexample`` is ``None`` when Spot and MONA agree."""

    formula: Formula
    counterexample: tuple[Label, ...] | None
    spot_states: int
    mona_states: int

    @property
    def agree(self) -> bool:
        return self.counterexample is None

    def __str__(self) -> str:
        if self.agree:
            return f"agree on {self.formula} ({self.spot_states} vs {self.mona_states} states)"
        word = " ".join("{" + ",".join(sorted(map(str, label))) + "}"
                        for label in self.counterexample or ())
        return f"DISAGREE on {self.formula}: word {word}"


def cross_check(formula: Formula, atoms: Iterable[Atom] = ()) -> CrossCheck:
    """Compare Spot's LTLf automaton with MONA's on every word over the formula's atoms (and
    ``atoms``, which changes nothing for agreeing automata but exercises unused letters)."""
    ours = ltl_to_automaton(formula, "ltlf")
    theirs = mona_automaton(formula)
    word = counterexample(ours, theirs, formula.atoms() | frozenset(atoms))
    return CrossCheck(
        formula,
        None if word is None else tuple(word),
        len(ours.states),
        len(theirs.states),
    )


def cross_check_many(formulas: Sequence[Formula], atoms: Iterable[Atom] = ()) -> list[CrossCheck]:
    require_mona()
    _ltlf2dfa()
    pool = frozenset(atoms)
    return [cross_check(f, pool) for f in formulas]
