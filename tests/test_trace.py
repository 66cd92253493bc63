"""Our own LTLf evaluator (``ltl2pddl.ltl.trace``): every operator on hand-made traces, the
last position, the two nexts, its limits, and agreement with Spot's automata on random
formulas and traces."""

from __future__ import annotations

import itertools
import random
import sys
import time

import pytest

from ltl2pddl import Atom
from ltl2pddl.errors import ArgumentTypeError, InputError
from ltl2pddl.ltl import ltl_to_automaton, parse_formula, random_formulas
from ltl2pddl.ltl.formula import FALSE, TRUE, And, Formula, Next, Not, Prop, WeakNext, conj
from ltl2pddl.ltl.trace import failing_conjuncts, holds_on_trace, truth_along

A, B, C = Atom("a"), Atom("b"), Atom("c")
ABC = [A, B, C]


def trace(text: str) -> list[frozenset[Atom]]:
    """``"a,ab,-"``: one label per comma, the letters of its atoms, ``-`` for none."""
    return [frozenset(Atom(ch) for ch in part if ch != "-") for part in text.split(",")]


def holds(formula: str, text: str) -> bool:
    return holds_on_trace(parse_formula(formula, semantics="ltlf"), trace(text))


# --------------------------------------------------------------------------- each operator


@pytest.mark.parametrize(("formula", "word", "expected"), [
    ("a", "a,-", True), ("a", "-,a", False), ("true", "-", True), ("false", "a", False),
    ("!a", "-", True), ("a & b", "ab", True), ("a & b", "a", False), ("a | b", "b", True),
    ("a -> b", "-", True), ("a -> b", "a", False), ("a <-> b", "ab", True),
    ("a <-> b", "b", False),
    # F and G range over the suffix, the current position included
    ("F a", "-,-,a", True), ("F a", "a,-", True), ("F a", "-,-", False),
    ("G a", "a,a,a", True), ("G a", "a,-,a", False), ("G a", "a", True),
    # U: b eventually, a until then (not needed at b itself)
    ("a U b", "a,a,b", True), ("a U b", "b", True), ("a U b", "a,a,a", False),
    ("a U b", "a,-,b", False), ("a U b", "a,a,b-", True),
    # W: U, or a to the end of the trace
    ("a W b", "a,a,a", True), ("a W b", "a,-,a", False), ("a W b", "a,b", True),
    ("a W b", "-", False),
    # R: b up to and including the first a, or b to the end
    ("a R b", "b,b,ab,-", True), ("a R b", "b,b,b", True), ("a R b", "b,-,ab", False),
    ("a R b", "a", False), ("a R b", "ab", True),
    # M: like R but a must come
    ("a M b", "b,b,ab,-", True), ("a M b", "b,b,b", False), ("a M b", "ab", True),
    ("a M b", "a", False),
])
def test_each_operator(formula: str, word: str, expected: bool) -> None:
    assert holds(formula, word) is expected


def test_strong_and_weak_next_differ_only_at_the_last_position() -> None:
    assert not holds("X a", "a")          # no next position: strong next is false
    assert holds("WX a", "a")             # ... and weak next true
    assert holds("WX false", "-")         # WX false marks the last position
    assert not holds("WX false", "-,-")
    assert holds("X a", "-,a") and holds("WX a", "-,a")
    assert not holds("X a", "-,-") and not holds("WX a", "-,-")
    assert holds("X X a", "-,-,a") and not holds("X X a", "-,a")
    assert holds("X !a", "-,-") and not holds("X !a", "-")  # !X a is not X !a
    assert holds("!X a", "-")
    assert holds("F(a & WX false)", "-,-,a") and not holds("F(a & WX false)", "a,-")
    assert holds("G(a -> X b)", "a,b") and not holds("G(a -> X b)", "-,a")
    assert holds("G(a -> WX b)", "-,a")


def test_boundaries_at_the_last_position() -> None:
    # At the last position every binary operator sees only that position.
    assert holds("a U b", "-,b") is False and holds("X(a U b)", "-,b")
    assert holds("X(a W b)", "-,a") and not holds("X(a W b)", "-,-")
    assert holds("X(a R b)", "-,b") and not holds("X(a R b)", "-,a")
    assert holds("X(a M b)", "-,ab") and not holds("X(a M b)", "-,b")
    assert holds("F G a", "-,a") and not holds("F G a", "a,-")  # "a at the end"
    assert holds("G F a", "-,a") and not holds("G F a", "a,-")  # the same over finite traces


def test_truth_along_gives_every_position() -> None:
    formula = parse_formula("a U b", semantics="ltlf")
    assert truth_along(formula, trace("a,-,a,b,-")) == [False, False, True, True, False]
    assert truth_along(parse_formula("X a", semantics="ltlf"), trace("-,a,a")) == [
        True, True, False]


def test_failing_conjuncts_name_the_parts_broken() -> None:
    g_a = parse_formula("G a", semantics="ltlf")
    f_b = parse_formula("F b", semantics="ltlf")
    f_c = parse_formula("F c", semantics="ltlf")
    formula = And((g_a, And((f_b, f_c))))
    assert failing_conjuncts(formula, trace("a,ab")) == [f_c]
    assert failing_conjuncts(formula, trace("a,-,c")) == [g_a, f_b]
    assert failing_conjuncts(formula, trace("ac,abc")) == []
    assert failing_conjuncts(f_b, trace("-")) == [f_b]


def test_shared_subtrees_and_labels_of_any_collection() -> None:
    shared = parse_formula("F(a & X b)", semantics="ltlf")
    formula = And((shared, Not(shared), shared))
    assert not holds_on_trace(formula, trace("a,b"))
    assert holds_on_trace(shared, [{A}, [B]])  # sets and lists of atoms are labels too


def test_deep_formulas_need_no_recursion() -> None:
    """Evaluation is iterative: far deeper than the parser allows (MAX_FORMULA_DEPTH = 100)
    and than Python's recursion limit."""
    depth = 5 * sys.getrecursionlimit()
    nested: Formula = Prop(A)
    for _ in range(depth):
        nested = WeakNext(Not(nested))
    assert holds_on_trace(nested, trace("-"))  # WX of anything holds at the last position
    chain: Formula = Prop(A)
    for _ in range(depth):
        chain = Next(chain)
    assert not holds_on_trace(chain, trace(",".join(["a"] * 50)))


def test_linear_in_formula_and_trace() -> None:
    """100 levels over 2000 states in well under a second (quadratic would be 2000x more)."""
    formula: Formula = Prop(A)
    for i in range(100):
        formula = parse_formula("F b", semantics="ltlf") if i == 0 else (
            And((Prop(A), Next(formula))) if i % 2 else Not(formula))
    labels = [frozenset({A, B} if i % 3 else {A}) for i in range(2000)]
    started = time.perf_counter()
    holds_on_trace(formula, labels)
    assert time.perf_counter() - started < 1.0


def test_bad_arguments_are_refused() -> None:
    formula = parse_formula("F a", semantics="ltlf")
    with pytest.raises(InputError, match="at least one state"):
        holds_on_trace(formula, [])
    with pytest.raises(ArgumentTypeError, match="formula must be a Formula"):
        holds_on_trace("F a", trace("a"))  # type: ignore[arg-type]
    with pytest.raises(ArgumentTypeError, match="sequence"):
        holds_on_trace(formula, {frozenset({A})})  # type: ignore[arg-type]
    with pytest.raises(ArgumentTypeError, match=r"labels\[1\] must be a set of atoms"):
        holds_on_trace(formula, [frozenset(), A])  # type: ignore[list-item]
    with pytest.raises(ArgumentTypeError, match="every node must be a Formula"):
        holds_on_trace(And((Prop(A), "b")), trace("a"))  # type: ignore[arg-type]


def test_constants_and_conj() -> None:
    assert holds_on_trace(TRUE, trace("-")) and not holds_on_trace(FALSE, trace("a,a"))
    assert holds_on_trace(conj(), trace("-"))  # the empty conjunction is true


# ------------------------------------------------------------------------ against Spot


def _traces(rng: random.Random) -> list[list[frozenset[Atom]]]:
    """Every trace of one or two states over a, b, c, and random ones of 3 to 7 states."""
    letters = [frozenset(s) for n in range(4) for s in itertools.combinations(ABC, n)]
    short = [list(w) for n in (1, 2) for w in itertools.product(letters, repeat=n)]
    long = [[rng.choice(letters) for _ in range(rng.randint(3, 7))] for _ in range(24)]
    return short + long


@pytest.mark.slow
def test_agrees_with_spot_on_random_formulas_and_traces() -> None:
    """~200 random LTLf formulas (every operator, both nexts, constants) over three atoms:
    our evaluator and Spot's minimal DFA accept the same traces, on every trace of one or
    two states and on 24 random longer ones each."""
    formulas = random_formulas(ABC, 200, seed=7, semantics="ltlf", sizes=(2, 10))
    rng = random.Random(11)
    disagreements = []
    verdicts = {True: 0, False: 0}
    for formula in formulas:
        automaton = ltl_to_automaton(formula, semantics="ltlf")
        for labels in _traces(rng):
            ours = holds_on_trace(formula, labels)
            verdicts[ours] += 1
            if ours != automaton.accepts(labels):
                disagreements.append(f"{formula} on {[sorted(map(str, x)) for x in labels]}: "
                                     f"ours {ours}")
                break
    assert not disagreements, "\n".join(disagreements[:10])
    # The sample is not trivial: both verdicts are common, most formulas use 2+ atoms.
    assert min(verdicts.values()) > 0.2 * sum(verdicts.values())
    assert sum(len(f.atoms()) >= 2 for f in formulas) > 100
