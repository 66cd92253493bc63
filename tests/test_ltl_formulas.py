"""LTL instructions: parsing (precedence, errors that point), co-safety, task samplers."""

from __future__ import annotations

import random
import subprocess
import sys

import pytest

from ltl2pddl import Atom, Object, Predicate, Signature, Universe
from ltl2pddl.io.atoms import AtomError
from ltl2pddl.ltl import (
    Always,
    And,
    Eventually,
    Formula,
    FormulaAtomError,
    FormulaSyntaxError,
    Implies,
    Next,
    Not,
    NotCoSafeError,
    Or,
    Prop,
    Until,
    WeakNext,
    is_cosafe,
    parse_formula,
    prop,
    random_formulas,
    sample_tasks,
)
from ltl2pddl.ltl.formula import Release, StrongRelease, WeakUntil

SIG = Signature(
    "rooms",
    predicates=(
        Predicate("Visited", ("room",)),
        Predicate("HasKey", ("color",)),
        Predicate("On", ("block", "block")),
    ),
    operators=(),
    type_parents=(("object", None), ("room", "object"), ("color", "object"), ("block", "object")),
)
U = Universe(
    SIG,
    tuple(Object(f"r{i}", "room") for i in range(1, 7))
    + (Object("red", "color"),)
    + tuple(Object(f"b{i}", "block") for i in range(1, 4)),
)


def v(room: str) -> Prop:
    return prop("Visited", room)


def plain(name: str) -> Prop:
    return Prop(Atom(name))


A, B, C = plain("a"), plain("b"), plain("c")


# --- parsing ------------------------------------------------------------------------------


def test_parses_the_instruction_examples() -> None:
    seq = parse_formula("F(Visited(r3) & F(Visited(r2) & F Visited(r4)))", U)
    assert seq == Eventually(And((v("r3"), Eventually(And((v("r2"), Eventually(v("r4"))))))))
    assert parse_formula("!Visited(r5) U HasKey(red)", U) == Until(
        Not(v("r5")), prop("HasKey", "red")
    )
    assert parse_formula("F On(b1,b2) | F On(b2,b3)", U) == Or(
        (Eventually(prop("On", "b1", "b2")), Eventually(prop("On", "b2", "b3")))
    )
    assert parse_formula("F On( b1 , b2 )", U) == Eventually(prop("On", "b1", "b2"))


def test_operators_and_spellings() -> None:
    assert parse_formula("a && b || !c", semantics=None) == Or((And((A, B)), Not(C)))
    assert parse_formula("a -> b", semantics=None) == Implies(A, B)
    assert parse_formula("true & !false", semantics=None) == parse_formula(
        "(true) & (!false)", semantics=None
    )
    assert parse_formula("X[!] a", semantics=None) == Next(A) == parse_formula("X a")
    assert parse_formula("WX a", semantics=None) == WeakNext(A)
    assert parse_formula("a W b", semantics=None) == WeakUntil(A, B)
    assert parse_formula("a M b", semantics=None) == StrongRelease(A, B)
    assert parse_formula("a R b", semantics=None) == Release(A, B)
    assert parse_formula("Done | Done()", semantics=None) == Or((plain("Done"), plain("Done")))
    assert parse_formula("GFa", semantics=None) == plain("GFa")  # a predicate name, not G F a


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("!a U b", Until(Not(A), B)),
        ("F a U b", Until(Eventually(A), B)),
        ("a U b U c", Until(A, Until(B, C))),
        ("a & b U c", And((A, Until(B, C)))),
        ("a | b & c", Or((A, And((B, C))))),
        ("a -> b -> c", Implies(A, Implies(B, C))),
        ("a | b -> c", Implies(Or((A, B)), C)),
        ("G !a", Always(Not(A))),
        ("!F a", Not(Eventually(A))),
        ("a & b & c", And((A, B, C))),
        ("a & (b & c)", And((A, And((B, C))))),
    ],
)
def test_precedence(text: str, expected: Formula) -> None:
    formula = parse_formula(text, semantics=None)
    assert formula == expected
    assert parse_formula(str(formula), semantics=None) == formula


def test_precedence_and_printing_agree_with_spot() -> None:
    """Spot parses our printed text (minimal parentheses) into the same formula as our tree."""
    import spot

    atoms = [Atom("a"), Atom("b"), Atom("c")]
    checked = 0
    for formula in random_formulas(atoms, 300, seed=7, sizes=(3, 10)):
        if any(isinstance(f, Next | WeakNext) for f in formula.subformulas()):
            continue  # our X is Spot's X[!], and Spot has no WX
        names = {atom: atom.predicate for atom in atoms}
        assert spot.formula(str(formula)) == spot.formula(formula.to_spot_string(names)), formula
        assert parse_formula(str(formula), semantics=None) == formula
        checked += 1
    assert checked > 100


def test_spot_string_uses_safe_names() -> None:
    formula = parse_formula("F On(b1,b2) & X !Visited(r1)", U)
    text = formula.to_spot_string()
    assert "(" in text and "On" not in text and "," not in text
    assert formula.propositions() == {
        "p0": Atom("On", ("b1", "b2")),
        "p1": Atom("Visited", ("r1",)),
    }
    assert "X[!]" in text


# --- syntax errors ------------------------------------------------------------------------


def test_unfinished_formula_points_at_the_end() -> None:
    text = "F(Visited(r3) &"
    with pytest.raises(FormulaSyntaxError) as info:
        parse_formula(text, U)
    error = info.value
    assert isinstance(error, ValueError)
    assert error.position == len(text)
    message = str(error)
    assert "expected" in message and "after '&'" in message
    assert f"position {len(text)}" in message
    caret_line = message.splitlines()[-1]
    assert caret_line.index("^") == 2 + len(text)


@pytest.mark.parametrize(
    ("text", "position", "words"),
    [
        ("F(Visited(r3)", 13, "expected ')' to close the '(' at position 1"),
        ("Visited(r3) Visited(r4)", 12, "unexpected 'Visited(r4)'"),
        ("F(Visited(r3) & )", 16, "unexpected ')'"),
        ("On(b1,", 6, "expected an object name"),
        ("On(b1 b2)", 6, "expected ',' or ')'"),
        ("", 0, "empty"),
        ("a $ b", 2, "unexpected character '$'"),
        ("a U", 3, "after 'U'"),
    ],
)
def test_syntax_errors_say_where_and_what(text: str, position: int, words: str) -> None:
    with pytest.raises(FormulaSyntaxError) as info:
        parse_formula(text, semantics=None)
    assert info.value.position == position
    assert words in str(info.value)
    assert info.value.expected


# --- atoms against the domain -------------------------------------------------------------


def test_unknown_predicate_suggests_names_and_gives_position() -> None:
    with pytest.raises(FormulaAtomError) as info:
        parse_formula("F Visited(r3) & F Visted(r2)", U)
    error = info.value
    assert isinstance(error, AtomError) and isinstance(error, ValueError)
    assert error.position == 18
    assert "did you mean Visited" in str(error)
    assert "position 18" in str(error)


def test_unknown_object_suggests_names() -> None:
    with pytest.raises(FormulaAtomError, match=r"unknown object 'r7'.*did you mean") as info:
        parse_formula("F Visited(r7)", U)
    assert info.value.position == 2


def test_wrong_arity_and_wrong_type() -> None:
    with pytest.raises(FormulaAtomError, match=r"On takes 2 argument"):
        parse_formula("F On(b1)", U)
    with pytest.raises(FormulaAtomError, match=r"'red' is a color, but Visited expects a room"):
        parse_formula("F Visited(red)", U)


def test_operator_glued_to_predicate_gets_a_hint() -> None:
    with pytest.raises(FormulaAtomError, match=r"put a space after it: F Visited"):
        parse_formula("FVisited(r4)", U)


def test_without_universe_any_atom_is_accepted() -> None:
    assert parse_formula("F Whatever(x,y)").atoms() == {Atom("Whatever", ("x", "y"))}


# --- co-safety ----------------------------------------------------------------------------


def test_not_cosafe_is_refused_naming_the_part() -> None:
    with pytest.raises(NotCoSafeError) as info:
        parse_formula("F Visited(r4) & G !Visited(r6)", U)
    message = str(info.value)
    assert "`G !Visited(r6)`" in message
    assert "ltlf" in message and "--semantics ltlf" in message
    assert info.value.subformulas == (Always(Not(v("r6"))),)


def test_same_formula_is_accepted_under_ltlf() -> None:
    formula = parse_formula("F Visited(r4) & G !Visited(r6)", U, semantics="ltlf")
    assert formula == And((Eventually(v("r4")), Always(Not(v("r6")))))


def test_plain_safety_formula_is_named_whole() -> None:
    with pytest.raises(NotCoSafeError, match=r"^`G !Visited\(r6\)` is not co-safe"):
        parse_formula("G !Visited(r6)", U)


def test_blame_follows_negations() -> None:
    with pytest.raises(NotCoSafeError) as info:
        parse_formula("!(F a & G b)")
    assert info.value.subformulas == (Not(Eventually(A)),)


def test_semantically_cosafe_formula_is_accepted() -> None:
    """Not in the syntactic fragment, but equivalent to F b: Spot's class check lets it pass."""
    formula = parse_formula("F(a & G b) | F b")
    assert is_cosafe(formula)
    assert is_cosafe(parse_formula("!G a", semantics=None))
    assert not is_cosafe(parse_formula("a W b", semantics=None))


def test_unknown_semantics_is_refused() -> None:
    with pytest.raises(ValueError, match=r"did you mean ltlf"):
        parse_formula("F a", semantics="ltl_f")  # type: ignore[arg-type]


def test_import_stays_light() -> None:
    code = (
        "import sys, ltl2pddl, ltl2pddl.ltl\n"
        "from ltl2pddl.ltl import parse_formula\n"
        "parse_formula('F(a & F b)', semantics=None)\n"
        "parse_formula('F(a & F b)')\n"  # syntactically co-safe: no Spot needed either
        "bad = [m for m in ('spot', 'torch', 'pybullet', 'ltlf2dfa') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# --- task samplers ------------------------------------------------------------------------

SUBGOALS = [Atom("Visited", (f"r{i}",)) for i in range(1, 7)]


def _sequence_length(f: Formula) -> int:
    """Length of ``F(a & F(b & ... F z))``, or an assertion error if it has another shape."""
    assert isinstance(f, Eventually), f
    if isinstance(f.operand, Prop):
        return 1
    assert isinstance(f.operand, And) and len(f.operand.operands) == 2, f
    head, rest = f.operand.operands
    assert isinstance(head, Prop), f
    return 1 + _sequence_length(rest)


def _is_p(f: Formula) -> bool:
    if isinstance(f, Prop):
        return True
    return isinstance(f, Or) and len(f.operands) == 2 and all(
        isinstance(c, Prop) for c in f.operands
    )


def _phi_depth(f: Formula) -> int:
    assert isinstance(f, Eventually), f
    if _is_p(f.operand):
        return 1
    assert isinstance(f.operand, And) and len(f.operand.operands) == 2, f
    p, rest = f.operand.operands
    assert _is_p(p), f
    return 1 + _phi_depth(rest)


def test_samplers_are_reproducible() -> None:
    for family in ("sequential", "or_sequential", "recursive"):
        first = sample_tasks(family, SUBGOALS, 30, seed=3)
        assert first == sample_tasks(family, SUBGOALS, 30, seed=3)
        assert first != sample_tasks(family, SUBGOALS, 30, seed=4)
        random.seed(0)  # the global generator must not matter
        assert first == sample_tasks(family, SUBGOALS, 30, seed=3)


def test_ltlf_tasks_use_g_u_and_x_and_read_back_under_ltlf() -> None:
    """The ``ltlf`` family exists for the engine check's finite-trace operators: all of
    them come up, and each task reads back as written, over distinct atoms."""
    seen: set[str] = set()
    for task in sample_tasks("ltlf", SUBGOALS, 60, seed=5):
        assert task.semantics == "ltlf" and task.family == "ltlf"
        assert parse_formula(task.text, semantics="ltlf") == task.formula
        kinds = {type(g).__name__ for g in task.formula.subformulas()}
        seen |= kinds & {"Always", "Until", "Next"}
        occurrences = sum(isinstance(g, Prop) for g in task.formula.subformulas())
        assert len(task.formula.atoms()) == occurrences  # distinct atoms
    assert seen == {"Always", "Until", "Next"}


def test_sequential_shape() -> None:
    lengths: set[int] = set()
    for task in sample_tasks("sequential", SUBGOALS, 200, seed=1):
        lengths.add(_sequence_length(task.formula))
        assert parse_formula(task.text) == task.formula
        assert len(task.formula.atoms()) == _sequence_length(task.formula)  # distinct subgoals
    assert lengths == {2, 3, 4, 5}


def test_or_sequential_shape() -> None:
    terms: set[int] = set()
    lengths: set[int] = set()
    for task in sample_tasks("or_sequential", SUBGOALS, 200, seed=2):
        assert isinstance(task.formula, Or)
        terms.add(len(task.formula.operands))
        lengths.update(_sequence_length(t) for t in task.formula.operands)
        assert parse_formula(task.text) == task.formula
    assert terms == {2, 3, 4}
    assert lengths == {1, 2, 3}


def test_recursive_shape() -> None:
    phi_depths: set[int] = set()
    conjuncts: set[int] = set()
    with_or = False
    for task in sample_tasks("recursive", SUBGOALS, 300, seed=5):
        parts: list[Formula] = []
        f = task.formula
        while isinstance(f, And):  # rec = rec & phi
            assert len(f.operands) == 2
            parts.append(f.operands[1])
            f = f.operands[0]
        parts.append(f)
        conjuncts.add(len(parts))
        for part in parts:
            phi_depths.add(_phi_depth(part))
        with_or |= any(isinstance(s, Or) for s in task.formula.subformulas())
        assert parse_formula(task.text) == task.formula
    assert conjuncts == {1, 2, 3}
    assert phi_depths == {1, 2, 3}
    assert with_or


def test_random_formulas_are_reproducible_and_cosafe_on_request() -> None:
    atoms = [Atom("a"), Atom("b"), Atom("c")]
    first = random_formulas(atoms, 50, seed=11)
    assert first == random_formulas(atoms, 50, seed=11)
    assert len(set(first)) == 50
    cosafe = random_formulas(atoms, 50, seed=11, semantics="cosafe")
    assert all(is_cosafe(f) for f in cosafe)
