"""Arguments are checked once, at the door of the function the user called (issue 30).

``parse_formula``, ``ltl_to_automaton``, ``compile_instruction`` and the calls ``ltl2pddl
solve`` makes for a learned model (``app.worlds.formula_of`` parses, ``automaton_of``,
``compile_product``) each check the instruction's semantics name, its tree (the parser
for text, ``check_tree`` for a tree built in code) and its co-safety once; what they call
trusts those values, so nothing is checked again layer after layer. Each checker is
counted where it is looked up, in every ltl2pddl module that imported it, so a check
added back anywhere on the way shows as a second call. Bad input is still refused at
the door, before Spot sees it, with the messages users read.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from unified_planning.model import Problem

# Every module on the way is imported before the checkers are wrapped: one imported later
# would bind the wrapper for good.
import ltl2pddl.app.worlds
import ltl2pddl.compile.automaton
import ltl2pddl.compile.instruction
import ltl2pddl.compile.product
import ltl2pddl.ltl.automaton
import ltl2pddl.ltl.chains
import ltl2pddl.ltl.conjunction
import ltl2pddl.ltl.progression
from learners import learn_model
from ltl2pddl.compile.instruction import compile_instruction
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.errors import ArgumentTypeError, InputError, UnknownName
from ltl2pddl.io.atoms import UnknownAtomName
from ltl2pddl.io.pddl_reader import read_pddl_problem
from ltl2pddl.ltl import (
    Always,
    And,
    Eventually,
    Formula,
    FormulaAtomError,
    Not,
    NotCoSafeError,
    Until,
    ltl_to_automaton,
    parse_formula,
    prop,
)
from ltl2pddl.ltl import formula as formula_module
from ltl2pddl.ltl.conjunction import conjuncts, instruction_automaton
from tests.pddl_problems import blocks_problem, domain_file
from tests.worlds import Corridor

UNIVERSE = Corridor(move=1.0).universe
UNTIL = "!At(c3) U At(c2)"  # Spot's automaton: no chain, no witnesses
BOTH = "F At(c2) & F At(c3)"  # conjuncts: each one's automaton, then the whole's
PARSED = {text: parse_formula(text, UNIVERSE) for text in (UNTIL, BOTH)}
TREE = Until(Not(prop("At", "c3")), prop("At", "c2"))

_CHECKERS = ("check_semantics", "check_tree", "check_cosafe", "expect_type")
Checks = Counter[tuple[str, object]]


@pytest.fixture
def checks(monkeypatch: pytest.MonkeyPatch) -> Iterator[Checks]:
    """Calls per checker and value while the test runs: the checkers wrapped in every
    ltl2pddl module that holds them, and each run of the parser (a text's tree check).
    ``expect_type`` is counted for str values only (a text, a semantics name): within one
    ``check_tree`` it meets each node twice, as a node and as an operand."""
    calls: Checks = Counter()
    modules = [m for name, m in sys.modules.items() if name.startswith("ltl2pddl")]
    for name in _CHECKERS:
        original = getattr(formula_module, name)

        def counted(value: object, *args: Any, _name: str = name,
                    _original: Callable[..., Any] = original, **kwargs: Any) -> Any:
            if _name != "expect_type" or isinstance(value, str):
                calls[(_name, value)] += 1
            return _original(value, *args, **kwargs)

        for module in modules:
            if getattr(module, name, None) is original:
                monkeypatch.setattr(module, name, counted)
    parse = formula_module._Parser.parse

    def parsed(self: Any) -> Formula:
        calls[("parse", self.text)] += 1
        return parse(self)

    monkeypatch.setattr(formula_module._Parser, "parse", parsed)
    yield calls


def _once(formula: Formula, text: str | None = None, conjuncts_too: bool = False,
          typed: bool = True) -> Checks:
    """What one call should check: the semantics name, the tree (parsed from ``text``, or
    ``check_tree``), its co-safety and the type of its text (unless the door tells a text
    from a tree by ``isinstance``, as ``compile_instruction`` does), each once. The
    conjuncts run side by side are formulas of their own, each checked co-safe once."""
    expected: Checks = Counter({("check_semantics", "cosafe"): 1,
                                ("expect_type", "cosafe"): 1, ("check_cosafe", formula): 1})
    if text is None:
        expected[("check_tree", formula)] = 1
    else:
        expected[("parse", text)] = 1
        if typed:
            expected[("expect_type", text)] = 1
    if conjuncts_too:
        expected.update(("check_cosafe", part) for part in conjuncts(formula))
    return expected


def _of_the_formula(checks: Checks, text: str | None = None) -> Checks:
    """``checks`` without the type checks of other str arguments (a product's name)."""
    return Counter({key: n for key, n in checks.items()
                    if key[0] != "expect_type" or key[1] in (text, "cosafe")})


@pytest.fixture(scope="module")
def model() -> LearnedModel:
    data = collect_dataset(Corridor(move=1.0, seed=0), trajectories=3, max_steps=6, seed=0)
    return learn_model(data, method="intersect", progress=False)


@pytest.fixture(scope="module")
def blocks(tmp_path_factory: pytest.TempPathFactory) -> Problem:
    path: Path = tmp_path_factory.mktemp("blocks") / "p.pddl"
    path.write_text(blocks_problem(3, 0).text, encoding="utf-8")
    return read_pddl_problem(domain_file("blocks"), path)


# --------------------------------------------------------------------------------------------
# One call, one check of each


def test_parse_formula_checks_once(checks: Checks) -> None:
    formula = parse_formula(UNTIL, UNIVERSE)
    assert _of_the_formula(checks, UNTIL) == _once(formula, UNTIL)


def test_ltl_to_automaton_checks_text_once(checks: Checks) -> None:
    ltl_to_automaton(UNTIL, universe=UNIVERSE, semantics="cosafe")
    assert _of_the_formula(checks, UNTIL) == _once(PARSED[UNTIL], UNTIL)


def test_ltl_to_automaton_checks_a_tree_once(checks: Checks) -> None:
    ltl_to_automaton(TREE, universe=UNIVERSE, semantics="cosafe", seconds=60.0)
    assert _of_the_formula(checks) == _once(TREE)


@pytest.mark.parametrize(("text", "encoding"), [(UNTIL, "auto"), (BOTH, "auto"),
                                                (BOTH, "parallel"), (BOTH, "single")])
def test_solve_checks_the_formula_once(checks: Checks, model: LearnedModel, text: str,
                                       encoding: str) -> None:
    """The calls ``ltl2pddl solve --model`` makes (``app.worlds.formula_of``,
    ``automaton_of``, then ``compile_product``): the formula is checked where it is
    parsed, and the automata of the whole and of its conjuncts trust it."""
    world = Corridor(move=1.0)
    formula = parse_formula(text, world.universe, semantics="cosafe")
    args = argparse.Namespace(semantics="cosafe", encoding=encoding)
    automaton = ltl2pddl.app.worlds.automaton_of(formula, args, seconds=60.0)
    compile_product(model, world.universe, world.reset(), automaton,
                    deadline=time.monotonic() + 60)
    side_by_side = len(conjuncts(formula)) > 1 and encoding != "single"
    assert _of_the_formula(checks, text) == _once(formula, text, side_by_side)


@pytest.mark.parametrize("formula", [
    "!in-hand(b1) U in-hand(b2)",
    "F in-hand(b1) & F in-hand(b2)",
    Until(Not(prop("in-hand", "b1")), prop("in-hand", "b2")),
])
def test_compile_instruction_checks_once(checks: Checks, blocks: Problem,
                                         formula: str | Formula) -> None:
    """``ltl2pddl solve --pddl``'s compilation."""
    product = compile_instruction(blocks, formula, "cosafe", seconds=60.0,
                                  deadline=time.monotonic() + 60)
    text = formula if isinstance(formula, str) else None
    assert product.user_formula is not None
    assert _of_the_formula(checks, text) == _once(product.user_formula, text,
                                                  len(conjuncts(product.formula)) > 1,
                                                  typed=False)


# --------------------------------------------------------------------------------------------
# Bad input is still refused at the door, before Spot


@pytest.fixture
def no_translation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every case here must be refused by the checks: reaching Spot is a failure."""

    def translated(*args: object, **kwargs: object) -> None:
        raise AssertionError("bad input reached Spot's translation")

    monkeypatch.setattr(ltl2pddl.ltl.automaton, "translate", translated)


_UNKNOWN_SEMANTICS = r"^unknown semantics 'cosafee' \(did you mean cosafe\?\); use one of: "
_UNKNOWN_AT = r"unknown predicate 'Att' \(did you mean At\?\); known: At, Adj"
_UNKNOWN_HAND = r"unknown predicate 'hnd-empty' \(did you mean hand-empty\?\)"


@pytest.mark.usefixtures("no_translation")
@pytest.mark.parametrize(("call", "error", "match"), [
    (lambda _: parse_formula("F At(c1)", UNIVERSE, semantics="cosafee"), UnknownName,
     _UNKNOWN_SEMANTICS),
    (lambda _: ltl_to_automaton("F At(c1)", semantics="cosafee"), UnknownName,
     _UNKNOWN_SEMANTICS),
    (lambda p: compile_instruction(p, "F hand-empty()", semantics="cosafee"), UnknownName,
     _UNKNOWN_SEMANTICS),
    (lambda _: parse_formula(5), ArgumentTypeError,  # type: ignore[arg-type]
     r"^parse_formula: formula must be a str, got int$"),
    (lambda _: ltl_to_automaton(5), ArgumentTypeError,  # type: ignore[arg-type]
     r"^ltl_to_automaton: formula must be a Formula or a str, got int$"),
    (lambda p: compile_instruction(p, 5), ArgumentTypeError,  # type: ignore[arg-type]
     r"^compile_instruction: formula must be a str, a Formula or None; got int$"),
    (lambda _: parse_formula("F Att(c1)", UNIVERSE), FormulaAtomError, rf"^{_UNKNOWN_AT}"),
    (lambda _: ltl_to_automaton("F Att(c1)", universe=UNIVERSE), FormulaAtomError,
     rf"^{_UNKNOWN_AT}"),
    (lambda _: ltl_to_automaton(Eventually(prop("Att", "c1")), universe=UNIVERSE),
     UnknownAtomName, rf"^ltl_to_automaton: formula: Att\(c1\): {_UNKNOWN_AT}$"),
    (lambda p: compile_instruction(p, "F hnd-empty()"), FormulaAtomError,
     rf"^{_UNKNOWN_HAND}"),
    (lambda p: compile_instruction(p, Eventually(prop("hnd-empty"))), FormulaAtomError,
     rf"^compile_instruction: formula: hnd-empty\(\): {_UNKNOWN_HAND}"),
    (lambda _: ltl_to_automaton(Always(prop("At", "c1"))), NotCoSafeError,
     r"^`G At\(c1\)` is not co-safe"),
    (lambda p: compile_instruction(p, "G hand-empty()"), NotCoSafeError,
     r"^`G hand-empty` is not co-safe"),
    # a tree is refused as its text is, whatever the encoding would have made of it
    (lambda p: compile_instruction(p, Always(prop("hand-empty")), encoding="linear"),
     NotCoSafeError, r"^`G hand-empty` is not co-safe"),
    (lambda p: compile_instruction(p, And((Eventually(prop("hand-empty")),
                                           Always(prop("in-hand", "b1"))))),
     NotCoSafeError, r"^`G in-hand\(b1\)` in `F hand-empty & G in-hand\(b1\)` is not co-safe"),
    (lambda p: compile_instruction(p, "!in-hand(b1) U in-hand(b2)", seconds="60"),
     ArgumentTypeError, r"^compile_instruction: seconds must be a finite number > 0, got str$"),
    (lambda p: compile_instruction(p, "F hand-empty()", seconds=0), InputError,
     r"^compile_instruction: seconds must be a finite number > 0, got 0$"),
    (lambda p: compile_instruction(p, "F hand-empty()", encoding="lineer"), InputError,
     r"^unknown encoding 'lineer'; use one of auto, single, parallel, linear$"),
    # instruction_automaton is documented for Python users: it checks its own door
    (lambda _: instruction_automaton("F a"), ArgumentTypeError,  # type: ignore[arg-type]
     r"^instruction_automaton: formula must be a Formula \(parse_formula makes one from "
     r"text\), got str$"),
    (lambda _: instruction_automaton(Eventually(prop("a")), "cosafee"), UnknownName,
     _UNKNOWN_SEMANTICS),
    (lambda _: instruction_automaton(Always(prop("a"))), NotCoSafeError,
     r"^`G a` is not co-safe"),
    (lambda _: instruction_automaton(Eventually(prop("a")), encoding="lineer"), InputError,
     r"^unknown encoding 'lineer'"),
    (lambda _: instruction_automaton(Eventually(prop("a")), seconds=-1), InputError,
     r"^instruction_automaton: seconds must be a finite number > 0, got -1$"),
])
def test_bad_input_is_refused_at_the_door(blocks: Problem, call: Callable[[Problem], object],
                                          error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        call(blocks)


def test_conjuncts_run_side_by_side_are_each_co_safe() -> None:
    """The whole may be co-safe while a conjunct is not (``F a & (G b | F a)`` is ``F a``):
    the conjunct's own automaton is refused, as before the checks moved to the door."""
    formula = parse_formula("F a & (G b | F a)")
    with pytest.raises(NotCoSafeError, match=r"^`G b` in `G b \| F a` is not co-safe"):
        instruction_automaton(formula, "cosafe", "parallel")
    assert instruction_automaton(formula, "cosafe", "single").accepting
