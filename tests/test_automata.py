"""Automata for instructions: the word convention, concrete words, and an exact cross-check of
Spot's LTLf automata against MONA's DFAs (through ltlf2dfa)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltl2pddl import Atom
from ltl2pddl.ltl import (
    Automaton,
    Equiv,
    Formula,
    Implies,
    Next,
    Not,
    NotCoSafeError,
    WeakNext,
    counterexample,
    is_syntactically_cosafe,
    letters,
    ltl_to_automaton,
    parse_formula,
    random_formulas,
    sample_tasks,
)
from ltl2pddl.ltl.liveness import live_states
from ltl2pddl.ltl.mona_check import (
    MonaUnavailable,
    cross_check,
    cross_check_many,
    mona_automaton,
    parse_mona_output,
    require_mona,
)


def visited(*rooms: str) -> frozenset[Atom]:
    return frozenset(Atom("Visited", (r,)) for r in rooms)


KEY = Atom("HasKey", ("red",))
NOTHING: frozenset[Atom] = frozenset()
ABC = [Atom("a"), Atom("b"), Atom("c")]


def assert_deterministic_complete(automaton: Automaton) -> None:
    for state in automaton.states:
        for label in letters(automaton.atoms):
            automaton.step(state, label)  # raises unless exactly one edge matches


# --- concrete words -----------------------------------------------------------------------


def test_sequence_formula() -> None:
    aut = ltl_to_automaton("F(Visited(r3) & F(Visited(r2) & F Visited(r4)))")
    assert aut.atoms == visited("r2", "r3", "r4")
    assert_deterministic_complete(aut)
    assert aut.accepts([visited("r3"), visited("r2"), visited("r4")])
    assert aut.accepts([NOTHING, visited("r3"), NOTHING, visited("r2"), visited("r4")])
    assert aut.accepts([visited("r3", "r2", "r4")])  # all three at once also counts
    assert not aut.accepts([visited("r3"), visited("r4"), visited("r2")])
    assert not aut.accepts([visited("r2"), visited("r3"), visited("r4")])
    # Co-safe: once satisfied, whatever follows does not matter (accepting is absorbing).
    assert aut.accepts([visited("r3"), visited("r2"), visited("r4"), NOTHING, visited("r5")])
    assert len(aut.accepting) == 1 and live_states(aut) == set(aut.states)


def test_avoid_until() -> None:
    aut = ltl_to_automaton("!Visited(r5) U HasKey(red)")
    assert_deterministic_complete(aut)
    assert aut.accepts([NOTHING, frozenset({KEY})])
    assert aut.accepts([frozenset({KEY}) | visited("r5")])  # the key comes first, at s0
    assert aut.accepts([NOTHING, frozenset({KEY}), visited("r5")])
    assert not aut.accepts([visited("r5"), frozenset({KEY})])
    assert not aut.accepts([NOTHING, NOTHING])
    dead = aut.run([visited("r5")])[-1]  # r5 before the key: the task has failed for good
    assert set(aut.states) - live_states(aut) == {dead}


def test_label_of_the_initial_state_is_read_first() -> None:
    now = ltl_to_automaton("HasKey(red)")
    assert now.accepts([frozenset({KEY})])
    assert not now.accepts([NOTHING, frozenset({KEY})])
    later = ltl_to_automaton("X HasKey(red)")
    assert later.accepts([NOTHING, frozenset({KEY})])
    assert not later.accepts([frozenset({KEY})])
    run = later.run([NOTHING, frozenset({KEY})])
    assert len(run) == 3 and run[0] == later.initial and run[-1] in later.accepting
    with pytest.raises(ValueError, match="at least one state"):
        now.accepts([])


def test_ltlf_reach_and_avoid() -> None:
    text = "F Visited(r4) & G !Visited(r6)"
    with pytest.raises(NotCoSafeError):
        ltl_to_automaton(text)
    aut = ltl_to_automaton(text, "ltlf")
    assert_deterministic_complete(aut)
    assert aut.accepts([NOTHING, visited("r2"), visited("r4")])
    assert aut.accepts([visited("r4")])
    assert not aut.accepts([NOTHING, visited("r6"), visited("r4")])
    assert not aut.accepts([visited("r4"), visited("r6")])  # LTLf: the whole trace counts
    assert not aut.accepts([NOTHING, visited("r2")])


def test_ltlf_strong_and_weak_next() -> None:
    strong = ltl_to_automaton("F(a & X b)", "ltlf")
    weak = ltl_to_automaton("F(a & WX b)", "ltlf")
    a, b = frozenset({Atom("a")}), frozenset({Atom("b")})
    assert not strong.accepts([NOTHING, a])  # no next position
    assert weak.accepts([NOTHING, a])
    assert strong.accepts([a, b]) and weak.accepts([a, b])


def test_semantic_cosafety_uses_universal_states() -> None:
    aut = ltl_to_automaton("F(a & G b) | F b")
    assert aut.accepts([frozenset({Atom("b")})])
    assert not aut.accepts([frozenset({Atom("a")})])
    assert len(aut.states) == 2


def test_trivial_formulas() -> None:
    for semantics in ("cosafe", "ltlf"):
        yes = ltl_to_automaton("true", semantics)
        no = ltl_to_automaton("false", semantics)
        assert yes.accepts([NOTHING]) and not no.accepts([NOTHING])
        assert len(yes.states) == len(no.states) == 1


def test_text_form_shows_the_guards() -> None:
    assert "-[!Visited(r4)]->" in str(ltl_to_automaton("F Visited(r4)"))


# --- exact cross-checks -------------------------------------------------------------------


def _has_next(formula: Formula) -> bool:
    return any(isinstance(f, Next | WeakNext) for f in formula.subformulas())


def _only_strong_next(formula: Formula, positive: bool = True) -> bool:
    """Every next is strong once negations are pushed inwards (``!X !a`` is a weak next)."""
    if isinstance(formula, Next) and not positive or isinstance(formula, WeakNext) and positive:
        return False
    if isinstance(formula, Not):
        return _only_strong_next(formula.operand, not positive)
    if isinstance(formula, Implies):
        return _only_strong_next(formula.left, not positive) and _only_strong_next(
            formula.right, positive
        )
    if isinstance(formula, Equiv):
        return not _has_next(formula)
    return all(_only_strong_next(c, positive) for c in formula.children)


def test_cosafe_and_ltlf_agree_where_they_should() -> None:
    """For a syntactically co-safe formula whose nexts are all strong (in negation normal form),
    a finite trace that satisfies it in LTLf is a good prefix; without X the converse holds
    too (an X-free formula holds on a finite trace iff on the trace with its last state
    repeated forever), so the automata are equivalent. The task families are X-free, so for
    them both semantics give the same automaton language."""
    formulas = [f for f in random_formulas(ABC, 400, seed=5, semantics="cosafe")
                if is_syntactically_cosafe(f) and _only_strong_next(f)]
    formulas += [t.formula for family in ("sequential", "or_sequential", "recursive")
                 for t in sample_tasks(family, ABC, 10, seed=1)]
    assert len(formulas) > 150
    for formula in formulas:
        cosafe, ltlf = ltl_to_automaton(formula), ltl_to_automaton(formula, "ltlf")
        if _has_next(formula):
            assert counterexample(ltlf, cosafe, ABC, "subset") is None, formula
        else:
            assert counterexample(ltlf, cosafe, ABC) is None, formula
    x_true = parse_formula("X true")
    assert counterexample(ltl_to_automaton(x_true, "ltlf"), ltl_to_automaton(x_true)) == [NOTHING]


def test_counterexample_is_a_shortest_distinguishing_word() -> None:
    a = ltl_to_automaton("F(a & F b)")
    b = ltl_to_automaton("F b")
    word = counterexample(a, b)
    assert word is not None and len(word) == 1
    assert a.accepts(word) != b.accepts(word)
    assert counterexample(a, a) is None


@pytest.mark.mona
def test_mona_is_installed() -> None:
    """Fails with the install command, never skips: MONA is the independent check."""
    assert Path(require_mona()).name == "mona"


def test_missing_mona_says_how_to_install_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # nothing on PATH
    with pytest.raises(MonaUnavailable, match="install it with `apt-get install -y mona`"):
        require_mona()
    with pytest.raises(MonaUnavailable, match="no `mona` on PATH"):
        mona_automaton(parse_formula("a"))


@pytest.mark.mona
def test_mona_output_alignment() -> None:
    """MONA's state 0 reads a dummy letter; after dropping it, ``a`` is read at position 0."""
    output = (
        "DFA for formula with free variables: P0 \n"
        "Initial state: 0\n"
        "Accepting states: 3 \n"
        "Rejecting states: 0 1 2 \n"
        "Transitions:\n"
        "State 0: X -> state 1\n"
        "State 1: 0 -> state 2\n"
        "State 1: 1 -> state 3\n"
        "State 2: X -> state 2\n"
        "State 3: X -> state 3\n"
    )
    dfa = parse_mona_output(output)
    assert dfa.variables == ("P0",) and dfa.accepting == {3}
    aut = mona_automaton(parse_formula("a"))
    a = frozenset({Atom("a")})
    assert aut.accepts([a]) and not aut.accepts([NOTHING, a])
    assert len(aut.states) == 3


@pytest.mark.mona
def test_spot_and_mona_agree_on_random_ltlf_formulas() -> None:
    formulas = random_formulas(ABC, 250, seed=2024, semantics="ltlf", sizes=(2, 10))
    results = cross_check_many(formulas)
    disagreements = [str(r) for r in results if not r.agree]
    assert not disagreements, "\n".join(disagreements)
    assert len(results) >= 200
    # The sample is not trivial: many use all three atoms and need several states.
    assert sum(len(f.atoms()) == 3 for f in formulas) > 50
    assert sum(r.spot_states >= 4 for r in results) > 50


@pytest.mark.mona
def test_cross_check_notices_a_wrong_automaton() -> None:
    """Sensitivity: MONA's automaton for the negation must disagree with Spot's for the formula,
    and so must Spot's co-safe automaton for a formula whose LTLf reading differs."""
    for formula in random_formulas(ABC, 10, seed=3, semantics="ltlf"):
        negated = mona_automaton(Not(formula))
        assert counterexample(ltl_to_automaton(formula, "ltlf"), negated) is not None
    result = cross_check(parse_formula("F Visited(r4) & G !Visited(r6)", semantics="ltlf"))
    assert result.agree and result.spot_states == result.mona_states == 3
