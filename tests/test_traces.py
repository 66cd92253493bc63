"""Trace files (JSON Lines): the format users write their logs in and ``Dataset.save``
writes. Round trips of the project's own data, the old ``dataset.json`` still loading,
what is inferred without a header or without operators, and a named error, at
``path:line:``, for every kind of bad file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    Transition,
    Universe,
)
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.data.dataset import DATASET_FORMAT, DATASET_SCHEMA_VERSION, Dataset
from ltl2pddl.data.traces import TRACES_SCHEMA, TraceFormatError, read_traces, write_traces
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError, RefusingToOverwrite, write_json
from skills.blocks import BlocksWorld
from skills.pddl.world import random_walk_dataset
from skills.reacher.twin import ReacherTwin
from skills.room import RoomWorld
from tests.pddl_problems import DOMAINS, ProblemFiles

HEADER = {"objects": {"port1": "port", "port2": "port", "car1": "car"},
          "predicates": {"ferry-at": ["port"], "car-at": ["car", "port"], "on": ["car"],
                         "deck-free": []}}
S0 = ["ferry-at(port2)", "deck-free()", "car-at(car1,port2)"]
S1 = ["ferry-at(port1)", "deck-free()", "car-at(car1,port2)"]
SAIL = {"state": S0, "action": "sail(port2,port1)", "next": S1}
FAIL = {"state": S1, "action": "board(car1,port2)", "failed": True}


def _write(path: Path, *lines: dict[str, Any] | str) -> Path:
    path.write_text("".join((line if isinstance(line, str) else json.dumps(line)) + "\n"
                            for line in lines))
    return path


# ------------------------------------------------------------------------ round trips


@pytest.fixture(scope="module")
def worlds(pddl_files: ProblemFiles) -> list[tuple[str, Dataset]]:
    """A few walks in each built-in world and in a problem of each of the tests' PDDL
    domains (typed, untyped, 0-ary atoms, a hierarchy, costs), collected once."""
    return [
        ("room", collect_dataset(RoomWorld(), 4, 30, seed=0)),
        ("blocks", collect_dataset(BlocksWorld(4), 4, 30, seed=1)),
        ("reacher", collect_dataset(ReacherTwin(), 4, 10, seed=2)),
        *((f"pddl-{d}", random_walk_dataset(pddl_files.read(d, 0), 4, 30, seed=3))
          for d in DOMAINS),
    ]


def test_datasets_of_every_built_in_world_round_trip_exactly(
        worlds: list[tuple[str, Dataset]], tmp_path: Path) -> None:
    for name, data in worlds:
        path = data.save(tmp_path / f"{name}.jsonl")
        loaded = Dataset.load(path)
        assert loaded == data, name
        assert loaded.universe == data.universe and loaded.trajectories == data.trajectories
        assert loaded.metadata == data.metadata, name
        assert [t.cost for t in loaded] == [t.cost for t in data], name


def test_costs_empty_walks_and_walks_that_come_back_to_the_start_survive(
        tmp_path: Path) -> None:
    """Markers keep the trajectories as they were: without them a walk that ends where the
    next begins would be one walk, and an empty one would vanish."""
    sig = Signature("tiny", (Predicate("at", ("cell",)),),
                    (OperatorSignature("go", (("a", "cell"), ("b", "cell"))),),
                    (("object", None), ("cell", "object")))
    universe = Universe(sig, (Object("c1", "cell"), Object("c2", "cell")))
    s1, s2 = frozenset({Atom("at", ("c1",))}), frozenset({Atom("at", ("c2",))})
    there, back = GroundAction("go", ("c1", "c2")), GroundAction("go", ("c2", "c1"))
    data = Dataset(universe, (
        (Transition(s1, there, s2, 7.5), Transition(s2, back, s1, 3)),
        (),
        (Transition(s1, back, s1, None),),
    ), {"note": "hand-made", "problem": "p1"})
    loaded = Dataset.load(data.save(tmp_path / "d.jsonl"))
    assert loaded == data and loaded.metadata == data.metadata
    assert [t.cost for t in loaded] == [7.5, 3, None]
    lines = (tmp_path / "d.jsonl").read_text().splitlines()
    header = json.loads(lines[0])
    assert (header["format"], header["schema_version"], header["problem"]) == (
        "ltl2pddl.traces", 1, "p1")
    assert json.loads(lines[-1]) == {"state": ["at(c1)"], "action": "go(c2,c1)",
                                     "failed": True}


def test_an_old_dataset_json_still_loads(tmp_path: Path) -> None:
    data = collect_dataset(RoomWorld(), 3, 20, seed=0)
    old = write_json(tmp_path / "dataset.json", DATASET_FORMAT, DATASET_SCHEMA_VERSION,
                     data.to_json())
    assert json.loads(old.read_text())["format"] == "ltl2pddl.dataset"
    loaded = Dataset.load(old)
    assert loaded == data and loaded.metadata == data.metadata


def test_written_files_follow_the_shipped_json_schema(worlds: list[tuple[str, Dataset]],
                                                      tmp_path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(TRACES_SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for name, data in worlds:
        for line in data.save(tmp_path / f"{name}.jsonl").read_text().splitlines():
            validator.validate(json.loads(line))
    for line in (HEADER, SAIL, FAIL, {"trajectory": "walk 3"},
                 {"state": ["p"], "action": "wait", "failed": True, "cost": 2}):
        validator.validate(line)
    for bad in ({**FAIL, "next": S1}, {**SAIL, "nxt": S1}, {"state": S0, "action": "a(b,,c)",
                                                            "next": S0}, {"predicates": {}}):
        assert not validator.is_valid(bad), bad


def test_the_schema_is_package_data() -> None:
    assert TRACES_SCHEMA.is_file()
    assert TRACES_SCHEMA.relative_to(Path(__file__).resolve().parents[1]) == Path(
        "ltl2pddl/io/schemas/traces.schema.json")
    pyproject = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text()
    assert '"ltl2pddl.io" = ["schemas/*.json"]' in pyproject


def test_write_traces_refuses_an_existing_file_and_writes_several_problems(
        tmp_path: Path) -> None:
    first = collect_dataset(RoomWorld(), 2, 10, seed=0)
    second = collect_dataset(RoomWorld(), 3, 10, seed=1)
    path = write_traces([first, second], tmp_path / "both.jsonl")
    with pytest.raises(RefusingToOverwrite, match="already exists"):
        write_traces(first, path)
    assert read_traces(path) == [first, second]
    write_traces(first, path, overwrite=True)
    assert read_traces([path]) == [first]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["both.jsonl"]  # no temporary left
    write_traces([first, second], path, overwrite=True)
    with pytest.raises(FileFormatError, match="holds 2 problems.*read_traces"):
        Dataset.load(path)


# ------------------------------------------------------------------ what is inferred


def test_without_a_header_everything_is_an_object_and_arities_come_from_use(
        tmp_path: Path) -> None:
    path = _write(tmp_path / "ferry.jsonl",
                  {"state": ["ferry-at(port2)", "deck-free"], "action": "sail(port2, port1)",
                   "next": ["ferry-at(port1)", "deck-free()"]},
                  "",
                  {"state": ["ferry-at(port1)", "deck-free()"], "action": "board(car1,port1)",
                   "failed": True, "cost": 2})
    (data,) = read_traces(path)
    sig = data.universe.signature
    assert sig.name == "ferry" and sig.type_parents == (("object", None),)
    assert [(p.name, p.types) for p in sig.predicates] == [("deck-free", ()),
                                                           ("ferry-at", ("object",))]
    assert [(o.name, o.parameters) for o in sig.operators] == [
        ("sail", (("X", "object"), ("X1", "object"))),
        ("board", (("X", "object"), ("X1", "object")))]
    assert [o.name for o in data.universe.objects] == ["port2", "port1", "car1"]
    assert len(data.trajectories) == 1  # the second line starts where the first ended
    assert data.transitions[1].next_state == data.transitions[1].state
    assert data.transitions[1].cost == 2


def test_operator_types_are_the_least_common_ancestor_of_their_uses(tmp_path: Path) -> None:
    header = {"domain": "ferry",
              "types": {"vehicle": "object", "car": "vehicle", "truck": "vehicle",
                        "port": None},
              "objects": {"p1": "port", "p2": "port", "car1": "car", "truck1": "truck"},
              "predicates": {"at": ["vehicle", "port"], "on": ["vehicle"]}}
    first = {"state": ["at(car1,p1)"], "action": "board(car1,p1)", "next": ["on(car1)"]}
    second = {"state": ["at(truck1,p2)"], "action": "board(truck1,p2)", "failed": True}
    third = {"state": ["at(truck1,p2)"], "action": "wait(p2)", "failed": True}
    path = _write(tmp_path / "t.jsonl", header, first, second, third)
    (data,) = read_traces(path)
    sig = data.universe.signature
    assert sig.name == "ferry"
    assert sig.type_parents == (("object", None), ("vehicle", "object"), ("car", "vehicle"),
                                ("truck", "vehicle"), ("port", None))
    assert [(o.name, o.parameters) for o in sig.operators] == [
        ("board", (("V", "vehicle"), ("P", "port"))), ("wait", (("P", "port"),))]
    assert [len(t) for t in data.trajectories] == [1, 2]
    declared = {**header, "operators": {"board": [["v", "vehicle"], "port"], "wait": ["port"]}}
    (data,) = read_traces(_write(tmp_path / "t.jsonl", declared, first, second, third))
    assert [(o.name, o.parameters) for o in data.universe.signature.operators] == [
        ("board", (("v", "vehicle"), ("P", "port"))), ("wait", (("P", "port"),))]


def test_several_files_share_one_vocabulary(tmp_path: Path) -> None:
    a = _write(tmp_path / "a.jsonl", HEADER, SAIL)
    b = _write(tmp_path / "b.jsonl", {**HEADER, "predicates": {"ferry-at": ["port"],
                                                             "extra": []}},
               {"state": ["ferry-at(port1)", "extra()"], "action": "board(car1,port1)",
                "failed": True},
               {**HEADER, "problem": "second"}, SAIL)
    datasets = read_traces([a, b])
    assert len(datasets) == 3 and datasets[2].metadata == {"problem": "second"}
    signatures = {(d.universe.signature.predicates, d.universe.signature.operators)
                  for d in datasets}
    assert len(signatures) == 1
    (predicates, operators) = signatures.pop()
    assert [p.name for p in predicates] == ["ferry-at", "car-at", "on", "deck-free", "extra"]
    assert [(o.name, [t for _, t in o.parameters]) for o in operators] == [
        ("sail", ["port", "port"]), ("board", ["car", "port"])]


# ------------------------------------------------------------------------- bad files


@pytest.mark.parametrize(("lines", "line", "message"), [
    ([HEADER, '{"state": ["ferry-at(port2)"], "action": "sail(port2,port1)", "next": [}'], 2,
     "not valid JSON (column"),
    ([HEADER, SAIL, {"state": S1, "action": "sail(port1)", "failed": True}], 3,
     "sail(port1): the operator sail takes 2 argument(s), as at "),
    ([HEADER, {**SAIL, "next": [*S1, "car-at(car1)"]}], 2,
     "next: car-at(car1): the predicate car-at takes 2 argument(s) (car, port), found 1"),
    ([HEADER, {**SAIL, "state": [*S0, "on(port1)"]}], 2,
     "state: on(port1): argument 1 of on is a car, but port1 is a port"),
    ([HEADER, {**SAIL, "state": [*S0, "on(car9)"]}], 2,
     "state: unknown object 'car9' in on(car9) (did you mean car1?)"),
    ([HEADER, {**SAIL, "action": "sail(port2,port7)"}], 2,
     "action: unknown object 'port7' in sail(port2,port7)"),
    ([HEADER, {**FAIL, "next": S1}], 2, "\"next\" on a failed line"),
    ([HEADER, SAIL, {"stat": S1, "action": "sail(port1,port2)", "next": S0}], 3,
     "neither 'state' (a transition) nor 'objects' (a header); the line's keys: 'stat', "
     "'action', 'next' (did you mean state?)"),
    ([HEADER, {**SAIL, "nxt": S1, "cots": 1}], 2,
     "unknown keys 'nxt', 'cots' (did you mean next?) (did you mean cost?) in a transition "
     "line; it takes state, action, next, failed, cost"),
    ([{**HEADER, "typs": {}}, SAIL], 1, "unknown key 'typs' (did you mean types?) in a header"),
    ([HEADER, {**SAIL, "state": [*S0, "flies(car1)"]}], 2,
     "state: unknown predicate 'flies' in flies(car1)"),
    ([HEADER, {"state": S0, "action": "sail(port2,port1)"}], 2,
     "a transition needs \"next\""),
    ([HEADER, {**SAIL, "action": "sail(port2 port1)"}], 2,
     "action: malformed 'sail(port2 port1)'"),
    ([HEADER, {**SAIL, "cost": "3"}], 2,
     "cost: expected a finite number >= 0, found the string '3'"),
    ([HEADER, {**SAIL, "cost": -1}], 2, "cost: expected a finite number >= 0, found the number -1"),
    ([HEADER, {**SAIL, "failed": "yes", "next": S1}], 2, "failed: expected a boolean"),
    ([HEADER, [SAIL]], 2, "a line: expected a JSON object ({...}), found a list of 1"),
    ([{**HEADER, "types": {"port": "object"}}, SAIL], 1,
     "the type of object car1 is 'car', which \"types\" does not declare"),
    ('{"objects": {"car1": "car", "car1": "port"}, "predicates": {}}', 1,
     "the key 'car1' appears twice"),
    ([HEADER, SAIL, HEADER], 3, "this header has no transitions after it"),
    ([HEADER, HEADER, SAIL], 1,
     "this header has no transitions after it (the next header is on line 2)"),
    ([SAIL, HEADER, SAIL], 2, "a header, but the file started without one (line 1)"),
    ([{"objects": {}}, SAIL], 1, "a header declares the predicates"),
    ([{**HEADER, "schema_version": 2}, SAIL], 1,
     "schema_version is 2, but this ltl2pddl reads version 1"),
    ([{**HEADER, "operators": {"sail": ["port", "port"]}}, FAIL], 2,
     "unknown operator 'board' in board(car1,port2); the header at "),
    ([{**HEADER, "operators": {"sail": ["port"]}}, SAIL], 2,
     "sail(port2,port1): sail takes 1 argument(s), as declared at "),
    ([{**HEADER, "types": {"car": "vehicle", "vehicle": "car", "port": None}}, SAIL], 1,
     "the type hierarchy has a cycle"),
    ([{**HEADER, "constants": ["home"]}, SAIL], 1,
     "constants[0]: 'home' is not among the objects"),
    ([HEADER, {"trajectory": [1]}], 2, "trajectory: expected a label"),
])
def test_a_bad_line_is_named_with_its_line_and_what_is_wrong(
        lines: list[Any] | str, line: int, message: str, tmp_path: Path) -> None:
    path = tmp_path / "bad.jsonl"
    if isinstance(lines, str):
        path.write_text(lines + "\n" + json.dumps(SAIL) + "\n")
    else:
        _write(path, *(json.dumps(x) if isinstance(x, list) else x for x in lines))
    with pytest.raises(TraceFormatError) as caught:
        read_traces(path)
    assert str(caught.value).startswith(f"{path}:{line}: "), str(caught.value)
    assert message in str(caught.value)
    assert (caught.value.path, caught.value.line) == (str(path), line)


def test_an_empty_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "empty.jsonl"
    path.write_text("\n  \n")
    with pytest.raises(TraceFormatError, match=f"^{path}:1: the file is empty"):
        read_traces(path)


def test_an_action_used_with_two_arities_across_files_names_both_places(
        tmp_path: Path) -> None:
    a = _write(tmp_path / "a.jsonl", {"state": ["p"], "action": "go(x,y)", "failed": True})
    b = _write(tmp_path / "b.jsonl", "", {"state": ["p"], "action": "go(x)", "failed": True})
    with pytest.raises(TraceFormatError) as caught:
        read_traces([a, b])
    assert str(caught.value) == (f"{b}:2: go(x): the operator go takes 2 argument(s), as at "
                                 f"{a}:1 (go(x,y)), but here 1")


@pytest.mark.parametrize(("second", "line", "message"), [
    ([SAIL], 1, "no header, but "),
    ([{**HEADER, "predicates": {"on": ["port"]}}, SAIL], 1,
     "predicate 'on' takes ['port'] here, but ['car'] at "),
    ([{**HEADER, "types": {"car": "object", "port": "car"}}, SAIL], 1,
     "type 'port' has the parent 'car' here"),
])
def test_files_read_together_must_agree(second: list[Any], line: int, message: str,
                                        tmp_path: Path) -> None:
    a = _write(tmp_path / "a.jsonl", {**HEADER, "types": {"car": "object", "port": "object"}},
               SAIL)
    b = _write(tmp_path / "b.jsonl", *second)
    with pytest.raises(TraceFormatError) as caught:
        read_traces([a, b])
    assert str(caught.value).startswith(f"{b}:{line}: ") and message in str(caught.value)


def test_nothing_but_a_path_or_paths_is_read(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="paths must be a path or a list of paths"):
        read_traces(5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="no trace files given"):
        read_traces([])


def test_a_deep_json_line_is_refused_by_name(tmp_path: Path) -> None:
    path = tmp_path / "deep.jsonl"
    path.write_text(json.dumps(HEADER) + "\n" + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(TraceFormatError, match=f"^{path}:2: nested deeper than the JSON"):
        read_traces(path)
