"""The symbolic core: successor semantics, files that users keep, and atom parsing."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from ltl2pddl import (
    Atom,
    Dataset,
    Effect,
    GroundAction,
    LearnedModel,
    LiftedAtom,
    Literal,
    Object,
    OperatorSignature,
    Outcome,
    Predicate,
    Rule,
    Signature,
    Transition,
    Universe,
)
from ltl2pddl.io.atoms import AtomError, parse_atom, parse_atoms
from ltl2pddl.io.files import FileFormatError, RefusingToOverwrite
from ltl2pddl.io.model_file import load_model, save_model

SIG = Signature(
    "toy",
    predicates=(Predicate("At", ("room",)), Predicate("Key", ("room", "color")),
                Predicate("Has", ("color",))),
    operators=(OperatorSignature("Go", (("X", "room"), ("Y", "room"))),),
    type_parents=(("object", None), ("room", "object"), ("color", "object")),
)
U = Universe(SIG, (Object("r1", "room"), Object("r2", "room"), Object("red", "color")))


def at(r: str) -> Atom:
    return Atom("At", (r,))


def la(p: str, *args: str) -> LiftedAtom:
    return LiftedAtom(p, args)


GO_KEY = Rule(
    "Go_1", "Go", (("X", "room"), ("Y", "room"), ("C", "color")), 2,
    (Literal(la("At", "X")), Literal(la("Key", "X", "C"))),
    (Outcome(Effect(frozenset({la("At", "Y"), la("Has", "C")}),
                    frozenset({la("At", "X"), la("Key", "X", "C")})), 1.0),),
)
GO_PLAIN = Rule(
    "Go_2", "Go", (("X", "room"), ("Y", "room")), 2,
    (Literal(la("At", "X")), Literal(la("Key", "X", "C"), False, (("C", "color"),))),
    (Outcome(Effect(frozenset({la("At", "Y")}), frozenset({la("At", "X")})), 0.8),),
)
MODEL = LearnedModel(SIG, (GO_PLAIN, GO_KEY), {"note": "hand-written"})


def test_effect_variables_are_bound_by_the_precondition() -> None:
    s = frozenset({at("r1"), Atom("Key", ("r1", "red"))})
    nxt = MODEL.predict(s, GroundAction("Go", ("r1", "r2")), U)
    assert nxt == frozenset({at("r2"), Atom("Has", ("red",))})


def test_negative_existential_and_stochastic_outcome() -> None:
    s = frozenset({at("r1")})
    dist = MODEL.distribution(s, GroundAction("Go", ("r1", "r2")), U)
    assert dist == [(frozenset({at("r2")}), 0.8), (s, pytest.approx(0.2))]


def test_failed_operator_leaves_state_unchanged() -> None:
    s = frozenset({at("r2")})
    assert MODEL.predict(s, GroundAction("Go", ("r1", "r2")), U) == s


def test_delete_then_add_like_pddl() -> None:
    eff = Effect(frozenset({la("At", "Y")}), frozenset({la("At", "X")}))
    assert eff.apply(frozenset({at("r1")}), {"X": "r1", "Y": "r1"}) == frozenset({at("r1")})


def test_rules_print_in_paper_notation() -> None:
    assert GO_PLAIN.format() == "Go(X,Y): pre At(X), ¬∃C Key(X,C); eff At(Y), ¬At(X) [p=0.80]"


def test_model_round_trip_and_refuses_to_overwrite(tmp_path) -> None:
    path = tmp_path / "model.json"
    save_model(MODEL, path)
    loaded = load_model(path)
    assert loaded.rules == MODEL.rules and loaded.signature == SIG
    with pytest.raises(RefusingToOverwrite, match="--force"):
        save_model(MODEL, path)
    save_model(MODEL, path, overwrite=True)
    assert not list(tmp_path.glob(".*tmp")), "atomic write left a temporary file"


def test_old_schema_version_and_corrupt_files_are_named(tmp_path) -> None:
    path = tmp_path / "model.json"
    save_model(MODEL, path)
    doc = json.loads(path.read_text())
    doc["schema_version"] = 0
    path.write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match="schema version 0"):
        load_model(path)
    path.write_text(path.read_text()[:40])
    with pytest.raises(FileFormatError, match="not valid JSON"):
        load_model(path)
    path.write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(FileFormatError, match="not a ltl2pddl.model file"):
        load_model(path)


# A model file as the previous release wrote it (schema 1: the rules under "operators").
SCHEMA_1_MODEL = """{"format": "ltl2pddl.model", "schema_version": 1,
 "signature": {"name": "toy", "types": [["object", null], ["room", "object"], ["color", "object"]],
  "predicates": [["At", ["room"]], ["Key", ["room", "color"]], ["Has", ["color"]]],
  "operators": [["Go", [["X", "room"], ["Y", "room"]]]]},
 "operators": [
  {"name": "Go_2", "operator": "Go", "parameters": [["X", "room"], ["Y", "room"]], "arity": 2,
   "precondition": [{"atom": ["At", ["X"]], "positive": true, "exists": []},
                    {"atom": ["Key", ["X", "C"]], "positive": false, "exists": [["C", "color"]]}],
   "outcomes": [{"add": [["At", ["Y"]]], "delete": [["At", ["X"]]], "probability": 0.8}],
   "support": 0},
  {"name": "Go_1", "operator": "Go", "parameters": [["X", "room"], ["Y", "room"], ["C", "color"]],
   "arity": 2,
   "precondition": [{"atom": ["At", ["X"]], "positive": true, "exists": []},
                    {"atom": ["Key", ["X", "C"]], "positive": true, "exists": []}],
   "outcomes": [{"add": [["At", ["Y"]], ["Has", ["C"]]],
                 "delete": [["At", ["X"]], ["Key", ["X", "C"]]], "probability": 1.0}],
   "support": 0}],
 "metadata": {"note": "hand-written"}}
"""


def test_model_file_of_the_previous_schema_still_loads(tmp_path) -> None:
    old = tmp_path / "old.json"
    old.write_text(SCHEMA_1_MODEL)
    loaded = load_model(old)
    assert loaded.rules == MODEL.rules and loaded.signature == SIG
    assert loaded.metadata == {"note": "hand-written"}
    save_model(loaded, tmp_path / "new.json")  # saved again, it is a current file
    doc = json.loads((tmp_path / "new.json").read_text())
    assert doc["schema_version"] == 2 and "rules" in doc and "operators" not in doc


def test_dataset_round_trip(tmp_path) -> None:
    s0 = frozenset({at("r1"), Atom("Key", ("r1", "red"))})
    a = GroundAction("Go", ("r1", "r2"))
    s1 = MODEL.predict(s0, a, U)
    ds = Dataset(U, ((Transition(s0, a, s1, 7.0), Transition(s1, a, s1, 1.0)),), {"seed": 3})
    ds.save(tmp_path / "d.json")
    back = Dataset.load(tmp_path / "d.json")
    assert back.transitions == ds.transitions and back.universe == U
    assert back.metadata == {"seed": 3}


def test_parse_atom_names_what_is_wrong() -> None:
    assert parse_atom("Has(red)", U) == Atom("Has", ("red",))
    assert parse_atoms("At(r1) & Has(red)", U) == [at("r1"), Atom("Has", ("red",))]
    with pytest.raises(AtomError, match="unknown predicate 'Hass'.*did you mean Has"):
        parse_atom("Hass(red)", U)
    with pytest.raises(AtomError, match="unknown object 'r3'"):
        parse_atom("At(r3)", U)
    with pytest.raises(AtomError, match="takes 2 argument"):
        parse_atom("Key(r1)", U)
    with pytest.raises(AtomError, match="'red' is a color"):
        parse_atom("At(red)", U)


def test_core_imports_without_torch_or_pybullet() -> None:
    code = (
        "import sys, ltl2pddl, ltl2pddl.app.cli, ltl2pddl.engines.solve, ltl2pddl.io.pddl_writer; "
        "ltl2pddl.app.cli.build_parser(); "  # its defaults come from learners.config
        "print('torch' in sys.modules, 'pybullet' in sys.modules, 'learners.api' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "False"]
