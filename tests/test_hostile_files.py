"""Hostile input to the readers: deeply nested formulas and JSON, and model and dataset files
whose fields lie about their types. Each must be refused with one message that names the
place to fix (the formula's position, the file and the field's path), never a
RecursionError or a silently wrong value, and valid files must keep loading."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.data.dataset import DATASET_FORMAT, DATASET_SCHEMA_VERSION, Dataset
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError, write_json
from ltl2pddl.io.model_file import load_model, save_model
from ltl2pddl.ltl.automaton import ltl_to_automaton
from ltl2pddl.ltl.formula import (
    MAX_FORMULA_DEPTH,
    FormulaSyntaxError,
    NotCoSafeError,
    check_cosafe,
    is_cosafe,
    parse_formula,
)
from skills.room import RoomWorld

# --------------------------------------------------------------------------------------------
# Deep formulas


def _left_nested(levels: int) -> str:
    """Three tree levels per parenthesis: ``((a & b | c -> d) & b | c -> d)``."""
    text = "a"
    for _ in range(levels):
        text = f"({text} & b | c -> d)"
    return text


@pytest.mark.parametrize(("text", "position"), [
    ("(" * (2 * MAX_FORMULA_DEPTH) + "a" + ")" * (2 * MAX_FORMULA_DEPTH), MAX_FORMULA_DEPTH),
    ("F " * (5 * MAX_FORMULA_DEPTH) + "a", 2 * MAX_FORMULA_DEPTH),
    ("!" * (3 * MAX_FORMULA_DEPTH) + "a", MAX_FORMULA_DEPTH),
    (" U ".join(["a"] * (5 * MAX_FORMULA_DEPTH)), 4 * MAX_FORMULA_DEPTH + 2),
])
def test_deep_nesting_is_refused_at_its_position_not_with_a_recursion_error(
    text: str, position: int
) -> None:
    with pytest.raises(FormulaSyntaxError) as caught:
        parse_formula(text, semantics=None)
    assert caught.value.position == position
    assert f"nests {MAX_FORMULA_DEPTH + 1} levels deep here, past the limit of " \
           f"{MAX_FORMULA_DEPTH}" in str(caught.value)


def test_a_tree_deeper_than_its_parentheses_is_refused_too() -> None:
    """Left operands open no parser level, so the tree's own depth is bounded as well."""
    with pytest.raises(FormulaSyntaxError, match=f"{MAX_FORMULA_DEPTH + 1} operators deep "
                                                 f"here, past the limit of {MAX_FORMULA_DEPTH}"):
        parse_formula(_left_nested(2 * MAX_FORMULA_DEPTH // 5), semantics=None)


@pytest.mark.parametrize("text", [
    "F " * (MAX_FORMULA_DEPTH - 1) + "a",
    "(" * MAX_FORMULA_DEPTH + "a" + ")" * MAX_FORMULA_DEPTH,
    " U ".join(["a"] * MAX_FORMULA_DEPTH),
    _left_nested(MAX_FORMULA_DEPTH // 3),
    "F(a & " * 49 + "F a" + ")" * 49,
])
def test_the_deepest_accepted_formulas_survive_every_later_stage(text: str) -> None:
    """What the parser accepts, printing, Spot, hashing and the co-safety check can walk."""
    formula = parse_formula(text, semantics=None)
    assert parse_formula(str(formula), semantics=None) == formula
    assert hash(formula) == hash(parse_formula(text, semantics=None))
    assert formula.to_spot_string()
    is_cosafe(formula)
    assert ltl_to_automaton(formula, semantics="ltlf").states


def test_blaming_a_deep_formula_that_is_not_cosafe_does_not_overflow() -> None:
    formula = parse_formula("G " * (MAX_FORMULA_DEPTH - 1) + "a", semantics=None)
    with pytest.raises(NotCoSafeError):
        check_cosafe(formula)


def test_the_cli_refuses_a_deep_formula_without_a_traceback(
    room_model: LearnedModel, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setattr(registry, "require", registry.engine)  # no engine imports: see test_errors
    path = save_model(room_model, tmp_path / "model.json")
    deep = "F " * 500 + "Visited(r3)"
    assert main(["solve", "--model", str(path), "--formula", deep]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ltl2pddl: error: the formula nests {MAX_FORMULA_DEPTH + 1} levels")
    assert "Traceback" not in err and "RecursionError" not in err


# --------------------------------------------------------------------------------------------
# Deep PDDL


_DEEP_DOMAIN = ("(define (domain d) (:requirements :strips) (:predicates (p) (q))"
                " (:action a :parameters () :precondition (p) :effect (q)))")


def _deep_problem(levels: int) -> str:
    goal = "(q)"
    for _ in range(levels):
        goal = f"(and {goal})"
    return f"(define (problem x) (:domain d) (:init (p)) (:goal {goal}))"


def test_pddl_nested_past_the_default_recursion_limit_is_read() -> None:
    """plan4past's output for a 32-step sequence nests 69 parentheses, which UP's reader
    fails on at Python's default recursion limit. What the reader takes, it reads whole:
    the plan solves the goal."""
    from unified_planning.plans import ActionInstance, SequentialPlan
    from unified_planning.shortcuts import PlanValidator

    from ltl2pddl.io.pddl_reader import read_pddl_text

    problem = read_pddl_text(_DEEP_DOMAIN, _deep_problem(300), "deep")
    plan = SequentialPlan([ActionInstance(problem.action("a"))])
    with PlanValidator(name="sequential_plan_validator") as validator:
        assert validator.validate(problem, plan).status.name == "VALID"
    assert validator.validate(problem, SequentialPlan([])).status.name == "INVALID"


def test_pddl_nested_past_the_reader_limit_names_its_depth() -> None:
    from ltl2pddl.io.pddl_reader import MAX_PDDL_DEPTH, read_pddl_text

    deep = MAX_PDDL_DEPTH + 4  # the ands, inside define and :goal, around (q)
    with pytest.raises(FileFormatError, match=f"deep problem nests {deep} parentheses deep; "
                                              f"at most {MAX_PDDL_DEPTH}"):
        read_pddl_text(_DEEP_DOMAIN, _deep_problem(MAX_PDDL_DEPTH + 1), "deep")


# --------------------------------------------------------------------------------------------
# Model files


@pytest.fixture
def model_doc(room_model: LearnedModel, tmp_path: Path) -> dict[str, Any]:
    path = save_model(room_model, tmp_path / "saved.json")
    document: dict[str, Any] = json.loads(path.read_text())
    return document


def _write(tmp_path: Path, document: Any, name: str = "model.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(document))
    return path


def _rule_with_negation(doc: dict[str, Any]) -> tuple[int, int]:
    """(rule, literal) of the first negative precondition literal of the room model."""
    for i, rule in enumerate(doc["rules"]):
        for j, lit in enumerate(rule["precondition"]):
            if not lit["positive"]:
                return i, j
    raise AssertionError("the room model has a negative precondition")


def test_a_valid_model_round_trips(room_model: LearnedModel, tmp_path: Path) -> None:
    loaded = load_model(save_model(room_model, tmp_path / "model.json"))
    assert loaded == room_model and loaded.metadata == room_model.metadata


def test_a_byte_order_mark_is_read_past_not_called_corruption(
        room_model: LearnedModel, tmp_path: Path) -> None:
    """Editors on some systems start UTF-8 files with one; JSON's reader called it a
    syntax error at line 1, column 1, and the message "corrupt"."""
    saved = save_model(room_model, tmp_path / "model.json")
    saved.write_bytes(b"\xef\xbb\xbf" + saved.read_bytes())
    assert load_model(saved) == room_model
    from ltl2pddl.io.pddl_reader import read_pddl_problem
    from ltl2pddl.io.pddl_writer import model_to_up_problem

    world = RoomWorld()
    exported = model_to_up_problem(room_model, world.universe, world.reset(seed=0), None)
    domain, problem = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    domain.write_bytes(b"\xef\xbb\xbf" + exported.domain_pddl.encode())
    problem.write_bytes(b"\xef\xbb\xbf" + exported.problem_pddl.encode())
    assert len(read_pddl_problem(domain, problem).actions) == len(exported.problem.actions)


def test_the_string_false_is_not_read_as_true(model_doc: dict[str, Any], tmp_path: Path) -> None:
    i, j = _rule_with_negation(model_doc)
    model_doc["rules"][i]["precondition"][j]["positive"] = "false"
    path = _write(tmp_path, model_doc)
    with pytest.raises(FileFormatError) as caught:
        load_model(path)
    assert str(caught.value) == (
        f"{path}: rules[{i}].precondition[{j}].positive: expected a boolean (true or false), "
        "found the string 'false'"
    )


Edit = Callable[[dict[str, Any]], None]


def _set_probability(value: Any) -> Edit:
    def edit(doc: dict[str, Any]) -> None:
        doc["rules"][0]["outcomes"][0]["probability"] = value
    return edit


def _set(*keys: str | int, value: Any) -> Edit:
    def edit(doc: dict[str, Any]) -> None:
        target: Any = doc
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value
    return edit


def _duplicate_predicate(doc: dict[str, Any]) -> None:
    doc["signature"]["predicates"].append(copy.deepcopy(doc["signature"]["predicates"][0]))


def _wrong_arity(doc: dict[str, Any]) -> None:
    doc["rules"][0]["precondition"][0]["atom"][1].append("X")


def _no_outcomes(doc: dict[str, Any]) -> None:
    doc["rules"][0]["outcomes"] = []


def _duplicate_rule(doc: dict[str, Any]) -> None:
    doc["rules"].append(copy.deepcopy(doc["rules"][0]))


def _missing_name(doc: dict[str, Any]) -> None:
    del doc["rules"][0]["name"]


def _over_one(doc: dict[str, Any]) -> None:
    outcome = doc["rules"][0]["outcomes"][0]
    doc["rules"][0]["outcomes"] = [outcome, dict(outcome, probability=0.9)]


@pytest.mark.parametrize(("edit", "message"), [
    (_set_probability(float("nan")),
     "rules[0].outcomes[0].probability: expected a finite number, found the number nan"),
    (_set_probability(-3), "rules[0].outcomes[0].probability: expected a number in [0.0, 1.0], "
                           "found the number -3"),
    (_set_probability("1"), "rules[0].outcomes[0].probability: expected a finite number, "
                            "found the string '1'"),
    (_over_one, "rules[0].outcomes: probabilities sum to"),
    (_no_outcomes, "rules[0].outcomes: a rule needs at least one outcome"),
    (_wrong_arity, "rules[0].precondition[0].atom[1]: "),
    (_set("rules", 0, "precondition", 0, "atom", 0, value="Nowhere"),
     "rules[0].precondition[0].atom[0]: unknown predicate 'Nowhere'"),
    (_set("rules", 0, "outcomes", 0, "add", 0, 1, 0, value="Q"),
     "rules[0].outcomes[0].add[0][1][0]: 'Q' is not a parameter of the rule"),
    (_set("rules", 0, "operator", value="FromTo2"),
     "rules[0].operator: unknown operator 'FromTo2' (did you mean FromTo?)"),
    (_set("rules", 0, "arity", value=True), "rules[0].arity: expected an integer, found true"),
    (_set("rules", 0, "support", value=-1), "rules[0].support: expected an integer at least 0"),
    (_duplicate_predicate, "signature.predicates["),
    (_set("signature", "predicates", 0, 1, 0, value="colour"),
     "signature.predicates[0][1][0]: unknown type 'colour'"),
    (_duplicate_rule, "duplicate rule name"),
    (_missing_name, "rules[0].name: missing"),
    (_set("metadata", value=[1, 2]), "metadata: expected an object, found a list of 2"),
    (_set("rules", value={"a": 1}), "rules: expected a list, found an object"),
])
def test_bad_model_fields_are_named_by_their_path(
    edit: Edit, message: str, model_doc: dict[str, Any], tmp_path: Path
) -> None:
    edit(model_doc)
    path = _write(tmp_path, model_doc)
    with pytest.raises(FileFormatError) as caught:
        load_model(path)
    assert str(caught.value).startswith(f"{path}: ")
    assert message in str(caught.value)
    assert isinstance(caught.value, InputError)


def test_duplicate_signature_names_say_where_the_first_one_is(
    model_doc: dict[str, Any], tmp_path: Path
) -> None:
    _duplicate_predicate(model_doc)
    count = len(model_doc["signature"]["predicates"])
    name = model_doc["signature"]["predicates"][0][0]
    with pytest.raises(FileFormatError, match=rf"signature\.predicates\[{count - 1}\]: duplicate "
                                              rf"predicate name '{name}' \(also at "
                                              r"signature\.predicates\[0\]\)"):
        load_model(_write(tmp_path, model_doc))


def test_a_schema_1_file_is_blamed_under_its_own_key(
    model_doc: dict[str, Any], tmp_path: Path
) -> None:
    model_doc["schema_version"] = 1
    model_doc["operators"] = model_doc.pop("rules")
    model_doc["operators"][0]["outcomes"] = []
    with pytest.raises(FileFormatError, match=r"operators\[0\]\.outcomes: a rule needs"):
        load_model(_write(tmp_path, model_doc))


def test_the_cli_reports_a_bad_model_field_in_one_line(
    model_doc: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setattr(registry, "require", registry.engine)  # no engine imports: see test_errors
    _set_probability(float("nan"))(model_doc)
    path = _write(tmp_path, model_doc)
    assert main(["solve", "--model", str(path), "--formula", "F Visited(r3)"]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [
        f"ltl2pddl: error: {path}: rules[0].outcomes[0].probability: expected a finite number, "
        "found the number nan"
    ]


@pytest.mark.parametrize("opening", ["[", '{"a":'])
@pytest.mark.parametrize("loader", [load_model, Dataset.load])
def test_json_nested_200000_deep_is_refused_naming_the_file(
    opening: str, loader: Callable[[Path], object], tmp_path: Path
) -> None:
    path = tmp_path / "deep.json"
    closing = "]" if opening == "[" else "}"
    path.write_text(opening * 200_000 + "1" + closing * 200_000)
    with pytest.raises(FileFormatError, match=f"{path} is nested deeper than the JSON reader"):
        loader(path)


def test_deep_metadata_is_refused(model_doc: dict[str, Any], tmp_path: Path) -> None:
    nested: Any = 1
    for _ in range(200):
        nested = [nested]
    model_doc["metadata"] = {"deep": nested}
    with pytest.raises(FileFormatError, match="metadata: nested deeper than 64 levels"):
        load_model(_write(tmp_path, model_doc))


# --------------------------------------------------------------------------------------------
# Dataset files


@pytest.fixture(scope="module")
def dataset() -> Dataset:
    return collect_dataset(RoomWorld(), trajectories=2, max_steps=10, seed=0)


@pytest.fixture
def dataset_doc(dataset: Dataset, tmp_path: Path) -> dict[str, Any]:
    """The older single-document format, which ``Dataset.load`` still reads (and checks
    field by field); ``Dataset.save`` writes trace files now (tests/test_traces.py)."""
    saved = write_json(tmp_path / "saved.json", DATASET_FORMAT, DATASET_SCHEMA_VERSION,
                       dataset.to_json())
    document: dict[str, Any] = json.loads(saved.read_text())
    return document


def test_a_valid_dataset_round_trips(dataset: Dataset, tmp_path: Path) -> None:
    loaded = Dataset.load(dataset.save(tmp_path / "dataset.json"))
    assert loaded.universe == dataset.universe
    assert loaded.trajectories == dataset.trajectories


def _first_atom_with_args(doc: dict[str, Any]) -> int:
    return next(i for i, (_, args) in enumerate(doc["atoms"]) if args)


def _negative_state(doc: dict[str, Any]) -> None:
    doc["trajectories"][0][0][0] = -1


def _negative_atom(doc: dict[str, Any]) -> None:
    doc["states"][0][0] = -1


def _unknown_object(doc: dict[str, Any]) -> None:
    doc["atoms"][_first_atom_with_args(doc)][1][0] = "r99"


def _atom_arity(doc: dict[str, Any]) -> None:
    connect = next(i for i, (name, _) in enumerate(doc["atoms"]) if name == "Connect")
    doc["atoms"][connect][1].append("r1")


def _action_arity(doc: dict[str, Any]) -> None:
    doc["trajectories"][0][0][2] = []


def _cost_string(doc: dict[str, Any]) -> None:
    doc["trajectories"][0][0][4] = "3"


def _unknown_predicate(doc: dict[str, Any]) -> None:
    doc["atoms"][0][0] = "Visted"


def _duplicate_object(doc: dict[str, Any]) -> None:
    doc["objects"].append(doc["objects"][0])


def _short_step(doc: dict[str, Any]) -> None:
    doc["trajectories"][0][0] = doc["trajectories"][0][0][:4]


@pytest.mark.parametrize(("edit", "message"), [
    (_negative_state, "trajectories[0][0][0]: expected an integer in 0.."),
    (_negative_atom, "states[0][0]: expected an integer in 0.."),
    (_unknown_object, "][1][0]: unknown object 'r99'"),
    (_atom_arity, "]: Connect takes 2 argument(s), found 3"),
    (_action_arity, "trajectories[0][0][2]: FromTo takes 2 argument(s), found 0"),
    (_cost_string, "trajectories[0][0][4]: expected a finite number, found the string '3'"),
    (_unknown_predicate, "atoms[0][0]: unknown predicate 'Visted' (did you mean Visited?)"),
    (_duplicate_object, "duplicate object name"),
    (_short_step, "trajectories[0][0]: expected a list of 5, found a list of 4"),
])
def test_bad_dataset_fields_are_named_by_their_path(
    edit: Edit, message: str, dataset_doc: dict[str, Any], tmp_path: Path
) -> None:
    edit(dataset_doc)
    path = _write(tmp_path, dataset_doc, "dataset.json")
    with pytest.raises(FileFormatError) as caught:
        Dataset.load(path)
    assert str(caught.value).startswith(f"{path}: ")
    assert message in str(caught.value)
