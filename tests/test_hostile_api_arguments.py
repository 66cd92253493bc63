"""Arguments of the wrong type or out of range at the Python API's entry points: each is
refused by name with what would be right, as an ``Ltl2pddlError`` (a wrong type also as a
``TypeError``), never an AttributeError, RecursionError or TypeError from deep inside, and
never accepted silently."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np
import pytest

import learners.api
import learners.config
from learners import LNNConfig, learn_model
from ltl2pddl.compile.product import ProductProblem, compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction, Universe
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.engines.solve import solve
from ltl2pddl.errors import ArgumentTypeError, InputError, Ltl2pddlError
from ltl2pddl.io.atoms import AtomError, UnknownAtomName
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from ltl2pddl.ltl.automaton import Automaton
from ltl2pddl.ltl.formula import (
    MAX_FORMULA_DEPTH,
    And,
    Formula,
    FormulaError,
    Not,
    Prop,
    check_tree,
    prop,
)
from tests.worlds import Corridor

FORMULA = "F At(c5)"


def _wrong_type(match: str) -> Any:
    """``pytest.raises`` for an ArgumentTypeError, checked to be both kinds it promises."""
    assert issubclass(ArgumentTypeError, TypeError) and issubclass(ArgumentTypeError, InputError)
    return pytest.raises(ArgumentTypeError, match=match)


@pytest.fixture(scope="module")
def data() -> Dataset:
    return collect_dataset(Corridor(move=1.0, seed=0), trajectories=3, max_steps=6, seed=0)


@pytest.fixture(scope="module")
def universe(data: Dataset) -> Universe:
    return data.universe


@pytest.fixture(scope="module")
def model(data: Dataset) -> LearnedModel:
    return learn_model(data, method="intersect", progress=False)


@pytest.fixture(scope="module")
def automaton(universe: Universe) -> Automaton:
    return ltl_to_automaton(FORMULA, universe=universe)


@pytest.fixture(scope="module")
def product(model: LearnedModel, universe: Universe, automaton: Automaton) -> ProductProblem:
    return compile_product(model, universe, Corridor(move=1.0).reset(), automaton)


# --------------------------------------------------------------------------------------------
# parse_formula, prop


@pytest.mark.parametrize("text", [None, 5, b"F At(c1)", ["F", "At(c1)"]])
def test_parse_formula_needs_a_str(text: object) -> None:
    with _wrong_type(rf"^parse_formula: formula must be a str, got {type(text).__name__}"
                     if text is not None else "^parse_formula: formula must be a str, got None"):
        parse_formula(text)  # type: ignore[arg-type]


@pytest.mark.parametrize("universe", ["room", {}])
def test_parse_formula_needs_a_universe_or_none(universe: object) -> None:
    with _wrong_type(r"parse_formula: universe must be a Universe or None, got "
                     rf"{type(universe).__name__}"):
        parse_formula(FORMULA, universe)  # type: ignore[arg-type]


@pytest.mark.parametrize("semantics", [5, ["cosafe"]])
def test_parse_formula_semantics_must_be_a_name(semantics: object) -> None:
    with _wrong_type(r"parse_formula: semantics must be a str, one of: cosafe, ltlf, got "
                     rf"{type(semantics).__name__}"):
        parse_formula(FORMULA, semantics=semantics)  # type: ignore[arg-type]


def test_parse_formula_still_reads_good_arguments(universe: Universe) -> None:
    assert str(parse_formula(FORMULA, universe, semantics=None)) == FORMULA
    assert str(parse_formula(FORMULA, None, semantics="ltlf")) == FORMULA


def test_prop_checks_its_names() -> None:
    with _wrong_type(r"^prop: predicate must be a str, got int"):
        prop(5, None)  # type: ignore[arg-type]
    with _wrong_type(r"^prop: args\[1\] must be a str, got None"):
        prop("Adj", "c1", None)  # type: ignore[arg-type]
    assert str(prop("Adj", "c1", "c2")) == "Adj(c1,c2)"


# --------------------------------------------------------------------------------------------
# ltl_to_automaton


@pytest.mark.parametrize("formula", [None, 42, ["F a"]])
def test_ltl_to_automaton_needs_a_formula_or_text(formula: object) -> None:
    with _wrong_type(r"ltl_to_automaton: formula must be a Formula or a str, got "):
        ltl_to_automaton(formula)  # type: ignore[arg-type]


def test_ltl_to_automaton_checks_semantics_and_universe() -> None:
    with _wrong_type(r"ltl_to_automaton: semantics must be a str, one of: cosafe, ltlf, "
                     r"got None"):
        ltl_to_automaton("F a", semantics=None)  # type: ignore[arg-type]
    with _wrong_type(r"ltl_to_automaton: universe must be a Universe or None, got str"):
        ltl_to_automaton("F At(r1)", universe="room")  # type: ignore[arg-type]


def _chain(levels: int) -> Formula:
    formula: Formula = prop("a")
    for _ in range(levels):
        formula = Not(formula)
    return formula


def test_a_formula_built_too_deep_is_refused_not_a_recursion_error() -> None:
    """The parser refuses such depths; a tree built in code used to reach the co-safety
    check's recursion and end in RecursionError."""
    with pytest.raises(FormulaError, match=rf"ltl_to_automaton: formula is more than "
                                           rf"{MAX_FORMULA_DEPTH} operators deep"):
        ltl_to_automaton(_chain(5000))
    check_tree(_chain(MAX_FORMULA_DEPTH - 1))  # the limit itself: nodes on the longest path
    with pytest.raises(FormulaError, match="deep"):
        check_tree(_chain(MAX_FORMULA_DEPTH))


def test_a_malformed_tree_is_named() -> None:
    with _wrong_type(r"an operand of Not must be a Formula, got str"):
        ltl_to_automaton(Not("a"))  # type: ignore[arg-type]
    with _wrong_type(r"And\.operands must be a tuple of formulas, got list"):
        ltl_to_automaton(And([prop("a"), prop("b")]))  # type: ignore[arg-type]
    with _wrong_type(r"atom Atom\(predicate='At', args=\['c1'\]\) must have a str predicate"):
        ltl_to_automaton(Prop(Atom("At", ["c1"])))  # type: ignore[arg-type]


def test_a_formula_object_is_checked_against_the_universe(universe: Universe) -> None:
    """A universe passed beside a Formula used to be ignored."""
    with pytest.raises(UnknownAtomName, match=r"ltl_to_automaton: formula: At\(c9\): "
                                              r"unknown object 'c9'"):
        ltl_to_automaton(Not(Not(prop("At", "c9"))), universe=universe)


# --------------------------------------------------------------------------------------------
# compile_product


def _compile(model: object, universe: object, automaton: object, init: object = None,
             **options: Any) -> ProductProblem:
    state = Corridor(move=1.0).reset() if init is None else init
    return compile_product(model, universe, state, automaton, **options)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [None, "model.json"])
def test_compile_product_needs_a_model(bad: object, universe: Universe,
                                       automaton: Automaton) -> None:
    with _wrong_type(r"^compile_product: model must be a LearnedModel, got "):
        _compile(bad, universe, automaton)


def test_compile_product_needs_a_universe(model: LearnedModel, automaton: Automaton) -> None:
    with _wrong_type(r"^compile_product: universe must be a Universe, got str"):
        _compile(model, "room", automaton)


def test_compile_product_needs_a_state_of_atoms(model: LearnedModel, universe: Universe,
                                                automaton: Automaton) -> None:
    with _wrong_type(r"^compile_product: init must be a frozenset of Atoms \(a State\), "
                     r"got str"):
        _compile(model, universe, automaton, init="At(c1)")
    with _wrong_type(r"^compile_product: init: every atom must be an Atom, got str"):
        _compile(model, universe, automaton, init=frozenset({"At(c1)"}))
    with pytest.raises(AtomError, match=r"^compile_product: init: At\(c1,c2\): At takes 1 "
                                        r"argument\(s\) \(cell\), got 2"):
        _compile(model, universe, automaton, init=frozenset({Atom("At", ("c1", "c2"))}))


@pytest.mark.parametrize("bad", [None, FORMULA])
def test_compile_product_needs_an_automaton(bad: object, model: LearnedModel,
                                            universe: Universe) -> None:
    with _wrong_type(r"^compile_product: automaton must be an Automaton \(what "
                     r"ltl_to_automaton returns\), got "):
        _compile(model, universe, bad)


def test_an_automaton_over_atoms_the_domain_does_not_have_is_named(
    model: LearnedModel, universe: Universe
) -> None:
    """Used to end in unified-planning's UPExpressionDefinitionError."""
    wrong = ltl_to_automaton("F At(c1,c2)")  # no universe: nothing checked the arity
    with pytest.raises(AtomError, match=r"^compile_product: automaton: At\(c1,c2\): At takes "
                                        r"1 argument\(s\) \(cell\), got 2"):
        _compile(model, universe, wrong)


@pytest.mark.parametrize("start", [999, -1])
def test_start_must_be_a_state_of_the_automaton(start: int, model: LearnedModel,
                                                universe: Universe,
                                                automaton: Automaton) -> None:
    """Used to be accepted, compiling a task that no plan solves."""
    states = ", ".join(map(str, automaton.states))
    with pytest.raises(InputError, match=rf"compile_product: start {start} is not a state of "
                                         rf"the automaton; its states are {states}$"):
        _compile(model, universe, automaton, start=start)


def test_start_must_be_an_int(model: LearnedModel, universe: Universe,
                              automaton: Automaton) -> None:
    with _wrong_type(r"compile_product: start must be an int \(a state of the automaton\) "
                     r"or None, got str"):
        _compile(model, universe, automaton, start="0")
    with _wrong_type(r"got bool"):
        _compile(model, universe, automaton, start=True)
    assert _compile(model, universe, automaton, start=1).initial_automaton_state == 1


def test_costs_must_be_a_function(model: LearnedModel, universe: Universe,
                                  automaton: Automaton) -> None:
    with _wrong_type(r"compile_product: costs must be a function from a GroundAction to its "
                     r"cost, or None; got int"):
        _compile(model, universe, automaton, costs=5)


def test_costs_that_are_no_number_name_the_action(model: LearnedModel, universe: Universe,
                                                  automaton: Automaton) -> None:
    with _wrong_type(r"compile_product: costs\(Step\(c\d,c\d\)\) must return a number, got "
                     r"str '1'"):
        _compile(model, universe, automaton, costs=lambda a: "1")
    for value in (math.nan, -1.0, math.inf):
        with pytest.raises(InputError, match=rf"compile_product: costs\(Step\(c\d,c\d\)\) must "
                                             rf"be finite and >= 0, got {value!r}"):
            _compile(model, universe, automaton, costs=lambda a, v=value: v)

    def cost(action: GroundAction) -> float:
        return float(np.float64(2.0))

    assert _compile(model, universe, automaton, costs=cost).problem.quality_metrics


# --------------------------------------------------------------------------------------------
# solve: every case is refused before a planner process starts


@pytest.mark.parametrize("bad", [None, "domain.pddl"])
def test_solve_needs_a_up_problem(bad: object) -> None:
    with _wrong_type(r"^solve: problem must be a unified_planning Problem \(such as "
                     r"compile_product\(\.\.\.\)\.problem\), got "):
        solve(bad)


def test_solve_hints_at_the_problem_of_a_product(product: ProductProblem) -> None:
    with _wrong_type(r"got ProductProblem; pass its \.problem$"):
        solve(product)  # the product itself, not its .problem


@pytest.mark.parametrize("planner", [None, 3])
def test_solve_needs_a_planner_name(planner: object, product: ProductProblem) -> None:
    with _wrong_type(r"^solve: planner must be a str, an engine name, got "):
        solve(product.problem, planner)  # type: ignore[arg-type]


@pytest.mark.parametrize("timeout", [math.nan, -5, 0, math.inf])
def test_solve_timeout_must_be_finite_and_positive(timeout: float,
                                                   product: ProductProblem) -> None:
    """NaN used to be accepted and answered TIMEOUT at once."""
    with pytest.raises(InputError, match=r"^solve: timeout must be a finite number > 0, got "):
        solve(product.problem, timeout=timeout)
    with _wrong_type(r"^solve: timeout must be a finite number > 0, got str"):
        solve(product.problem, timeout="60")  # type: ignore[arg-type]


def test_solve_memory_must_be_a_positive_int(product: ProductProblem) -> None:
    with pytest.raises(InputError, match=r"^solve: memory_mb must be an int >= 1, got -1"):
        solve(product.problem, memory_mb=-1)
    with _wrong_type(r"^solve: memory_mb must be an int >= 1, got str"):
        solve(product.problem, memory_mb="1024")  # type: ignore[arg-type]


def test_solve_params_must_be_a_mapping_of_names(product: ProductProblem) -> None:
    """``params="x"`` used to end in dict()'s ValueError."""
    for bad in ("x", {1: "a"}):
        with _wrong_type(r"^solve: params must be a mapping from str parameter names to "
                         r"values, or None"):
            solve(product.problem, params=bad)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# learn_model and LNNConfig


@pytest.fixture
def no_learning(monkeypatch: pytest.MonkeyPatch) -> None:
    """Bad arguments must fail in the checks: reaching the learner is a failure."""

    def learning_started(*args: object, **kwargs: object) -> None:
        raise AssertionError("bad input reached the learner")

    monkeypatch.setattr(learners.api, "_cluster_effects", learning_started)


@pytest.mark.usefixtures("no_learning")
@pytest.mark.parametrize(("override", "error", "match"), [
    ({"epochs": "5"}, ArgumentTypeError, r"LNNConfig: epochs must be an int >= 1, got str"),
    ({"epochs": 1.5}, ArgumentTypeError, r"LNNConfig: epochs must be an int >= 1, got float"),
    ({"epochs": None}, ArgumentTypeError, r"LNNConfig: epochs must be an int >= 1, got None"),
    ({"conjunctions": True}, ArgumentTypeError,
     r"LNNConfig: conjunctions must be an int >= 1, got bool"),
    ({"min_epochs": -1}, InputError, r"LNNConfig: min_epochs must be an int >= 0, got -1"),
    ({"learning_rate": math.inf}, InputError,
     r"LNNConfig: learning_rate must be a finite number > 0, got inf"),
    ({"learning_rate": "0.1"}, ArgumentTypeError,
     r"LNNConfig: learning_rate must be a finite number > 0, got str"),
    ({"l2": math.inf}, InputError, r"LNNConfig: l2 must be a finite number >= 0, got inf"),
    ({"l2": math.nan}, InputError, r"LNNConfig: l2 must be a finite number >= 0, got nan"),
])
def test_every_hyper_parameter_is_checked_by_name(
    data: Dataset, override: dict[str, Any], error: type[Ltl2pddlError], match: str
) -> None:
    with pytest.raises(error, match=match):
        learn_model(data, progress=False, **override)
    with pytest.raises(error, match=match):
        LNNConfig(**override)


def test_every_config_field_has_a_check() -> None:
    """A field added to LNNConfig without a bound would go unchecked."""
    checked = set(learners.config._COUNTS) | set(learners.config._RATES)
    assert checked == {f.name for f in fields(LNNConfig)}
    numpy_seven: Any = np.int64(7)
    assert LNNConfig(learning_rate=1, epochs=numpy_seven) == LNNConfig(learning_rate=1.0,
                                                                       epochs=7)
    assert type(LNNConfig(epochs=numpy_seven).epochs) is int  # JSON-ready


@pytest.mark.usefixtures("no_learning")
@pytest.mark.parametrize("config", ["fast", {"epochs": 5}])
def test_config_must_be_an_lnn_config(data: Dataset, config: object) -> None:
    with _wrong_type(r"learn_model: config must be an LNNConfig or None \(for single "
                     r"hyper-parameters, pass them as keywords, e\.g\. epochs=300\), got "):
        learn_model(data, config=config, progress=False)  # type: ignore[arg-type]


@pytest.mark.usefixtures("no_learning")
@pytest.mark.parametrize(("seed", "error"), [
    (-1, InputError), (2**70, InputError), (2**32, InputError),
    ("0", ArgumentTypeError), (1.5, ArgumentTypeError), (True, ArgumentTypeError),
])
def test_seed_must_be_an_int_numpy_and_torch_can_use(data: Dataset, seed: object,
                                                    error: type[Ltl2pddlError]) -> None:
    with pytest.raises(error, match=r"^learn_model: seed must be an int from 0 to 4294967295, "
                                    r"got "):
        learn_model(data, seed=seed, progress=False)  # type: ignore[arg-type]


@pytest.mark.usefixtures("no_learning")
def test_flags_and_method_must_have_their_types(data: Dataset) -> None:
    with _wrong_type(r"^learn_model: completion must be a bool, got str"):
        learn_model(data, completion="no", progress=False)  # type: ignore[arg-type]
    with _wrong_type(r"^learn_model: method must be a str, one of: lnn, intersect, got int"):
        learn_model(data, method=1, progress=False)  # type: ignore[arg-type]


@pytest.mark.usefixtures("no_learning")
def test_good_seeds_still_reach_the_learner(data: Dataset) -> None:
    for seed in (0, 2**32 - 1, np.int64(3)):
        with pytest.raises(AssertionError, match="reached the learner"):
            learn_model(data, seed=seed, progress=False)  # type: ignore[arg-type]
