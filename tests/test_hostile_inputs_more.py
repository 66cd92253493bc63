"""More of the hostile sweep: inputs that hung, passed silently or spoke in tracebacks —
pipes as files, cyclic type trees, wrong JSON types in a model's header and metadata,
PDDL that UP cannot parse, argparse's refusals and PyBullet's start-up banner."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Signature
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.engines import registry
from ltl2pddl.errors import ArgumentTypeError, InputError
from ltl2pddl.io.files import FileFormatError, UnreadableFile
from ltl2pddl.io.model_file import load_model, save_model
from ltl2pddl.io.pddl_reader import read_pddl_problem
from tests.pddl_problems import domain_file, suite

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def model_path(room_model: LearnedModel, tmp_path: Path) -> Path:
    return save_model(room_model, tmp_path / "model.json")


def _edited(path: Path, edit: Any) -> Path:
    document = json.loads(path.read_text())
    edit(document)
    path.write_text(json.dumps(document))
    return path


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ltl2pddl") and "error: " in lines[0], lines
    return lines[0]


@pytest.mark.parametrize("loader", [load_model, Dataset.load])
def test_a_pipe_given_as_a_file_is_refused_instead_of_waiting_for_ever(
        loader: Any, tmp_path: Path) -> None:
    fifo = tmp_path / "model.json"
    os.mkfifo(fifo)
    with pytest.raises(UnreadableFile, match="not a regular file"):
        loader(fifo)


@pytest.mark.parametrize("path", [None, 5, b"model.json", ["model.json"]])
def test_a_path_of_the_wrong_type_is_named(path: Any) -> None:
    with pytest.raises(ArgumentTypeError, match=f"expected a file path.*got {type(path).__name__}"):
        load_model(path)


@pytest.mark.parametrize("version", [True, 1.0, "2"])
def test_a_schema_version_that_is_not_an_integer_is_refused(
        version: Any, model_path: Path) -> None:
    _edited(model_path, lambda doc: doc.__setitem__("schema_version", version))
    with pytest.raises(FileFormatError, match="schema_version must be an integer"):
        load_model(model_path)


def test_a_cyclic_type_hierarchy_is_refused_instead_of_looping() -> None:
    with pytest.raises(InputError, match=r"cycle \(room -> place -> room\)"):
        Signature("loop", (), (), (("object", None), ("room", "place"), ("place", "room")))


@pytest.mark.parametrize(("world", "words"), [
    ([1, 2], "metadata.world must be an object"),
    ("room", "metadata.world must be an object"),
    ({"domain": ["room"]}, 'metadata.world.domain must be a name (a string), got ["room"]'),
    ({"layout": {"name": "default"}}, "metadata.world.layout must be a name"),
])
def test_solve_names_a_bad_world_in_the_model_metadata(
        world: Any, words: str, model_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(registry, "require", registry.engine)  # no engine is started
    _edited(model_path, lambda doc: doc["metadata"].__setitem__("world", world))
    assert main(["solve", "--model", str(model_path), "--formula", "F At(r3)"]) == 2
    assert words in _one_error_line(capsys)


def _pddl_pair(tmp_path: Path, domain: str | None = None, problem: str | None = None
               ) -> tuple[Path, Path]:
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(domain if domain is not None else domain_file("porter").read_text())
    p.write_text(problem if problem is not None else suite("porter")[0].text)
    return d, p


@pytest.mark.parametrize(("domain", "problem", "culprit"), [
    (None, "", "problem.pddl"),
    (None, "((define (problem x)))", "problem.pddl"),
    ("(define (domain porter) (:predicates (at ?x)) (:action", None, "domain.pddl"),
    (None, "(define (problem x) (:domain porter) (:objects a) (:init (teleported a)) "
           "(:goal (robot-in a)))", "problem.pddl"),
])
def test_pddl_that_unified_planning_cannot_read_names_the_file(
        domain: str | None, problem: str | None, culprit: str, tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=f"{culprit}: not PDDL that unified-planning"):
        read_pddl_problem(*_pddl_pair(tmp_path, domain, problem))


def test_a_problem_of_another_domain_is_refused(tmp_path: Path) -> None:
    problem = suite("porter")[0].text.replace("(:domain porter)", "(:domain lift)")
    with pytest.raises(FileFormatError, match="a problem of domain 'lift', but .* defines "
                                              "domain 'porter'"):
        read_pddl_problem(*_pddl_pair(tmp_path, problem=problem))
    assert read_pddl_problem(*_pddl_pair(tmp_path)).name  # the pair itself reads


@pytest.mark.parametrize("argv", [
    [], ["frobnicate"], ["bench"], ["solve", "--formula", "F At(r1)", "--seed", "-1"],
    ["learn", "--out", "x", "--trajectories", "0"], ["solve", "--frobnicate"],
])
def test_argparse_refusals_are_one_line_pointing_to_help(
        argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    assert "--help`)" in _one_error_line(capsys)


def test_an_empty_goal_is_refused_before_collecting(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["learn", "--out", str(tmp_path / "out"), "--goal", "  ", "--quiet"]) == 2
    assert "--goal is empty" in _one_error_line(capsys)
    assert "collecting" not in capsys.readouterr().out
    assert not (tmp_path / "out" / "dataset.jsonl").exists()


@pytest.mark.pybullet
def test_pybullet_prints_no_banner_on_stderr() -> None:
    """PyBullet's C module announces its build time on stderr when imported, which would
    be a second line beside every one-line error of a blocks command."""
    done = subprocess.run([sys.executable, "-c", "import skills.blocks.pybullet_world"],
                          cwd=REPO, capture_output=True, text=True, timeout=120, check=True)
    assert done.stderr == ""
