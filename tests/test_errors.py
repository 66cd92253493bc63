"""One root for the project's exceptions, and a command line that tells a user's mistake
from a bug: the first is one line and exit status 2, the second keeps its traceback."""

from __future__ import annotations

import ast
import builtins
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import learners
import ltl2pddl
import skills
from ltl2pddl.app.cli import main
from ltl2pddl.core.symbols import Signature
from ltl2pddl.engines import registry
from ltl2pddl.engines.solve import InvalidPlan, PlannerNotAvailable
from ltl2pddl.errors import EngineError, InputError, Ltl2pddlError, UnknownName
from ltl2pddl.io.files import NoSuchFile, RefusingToOverwrite, UnreadableFile
from ltl2pddl.io.model_file import load_model
from ltl2pddl.ltl import parse_formula
from skills.room import RoomWorld

PACKAGES = (ltl2pddl, learners, skills)
ROOT = Path(ltl2pddl.__file__).resolve().parent.parent

USER_ERROR_BUILTINS = frozenset({
    "ValueError", "KeyError", "RuntimeError", "LookupError", "FileNotFoundError", "OSError",
    "Exception",
})
"""Builtins that, raised by our code, reach a user as a traceback instead of one line."""

BUILTIN_RAISE_ALLOWLIST: frozenset[tuple[str, str]] = frozenset()
"""(file, exception) pairs allowed to raise one of USER_ERROR_BUILTINS; keep it empty."""


def _all_modules() -> list[str]:
    names = []
    for package in PACKAGES:
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, f"{package.__name__}.")]
    return names


@pytest.mark.pybullet  # importing every module imports skills.blocks.pybullet_world
def test_every_project_exception_derives_from_the_root() -> None:
    """Catching Ltl2pddlError catches every exception the project defines."""
    found = []
    for name in _all_modules():
        module = importlib.import_module(name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if obj.__module__ == name and issubclass(obj, BaseException):
                found.append(obj)
    strays = [f"{c.__module__}.{c.__qualname__}" for c in found
              if not issubclass(c, Ltl2pddlError)]
    assert not strays, f"exceptions outside the Ltl2pddlError hierarchy: {strays}"
    assert {c.__name__ for c in found} >= {
        "InvalidPlan", "PlannerNotAvailable", "FormulaSyntaxError", "AtomError",
        "RefusingToOverwrite", "StateLimitReached", "UnknownName", "NoSuchFile",
    }


def test_project_exceptions_keep_their_builtin_bases() -> None:
    """Code written against ``except ValueError`` / ``KeyError`` / ``FileExistsError`` keeps
    working."""
    assert issubclass(InputError, ValueError)
    assert issubclass(UnknownName, KeyError) and issubclass(UnknownName, ValueError)
    assert issubclass(EngineError, RuntimeError)
    assert issubclass(InvalidPlan, EngineError) and issubclass(PlannerNotAvailable, EngineError)
    assert issubclass(RefusingToOverwrite, FileExistsError)
    assert issubclass(NoSuchFile, FileNotFoundError) and issubclass(NoSuchFile, UnreadableFile)


def _builtin_raises(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Raise) and node.exc is not None:
            target = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if (isinstance(target, ast.Name) and target.id in USER_ERROR_BUILTINS
                    and getattr(builtins, target.id, None) is not None):
                out.append((node.lineno, target.id))
    return out


def test_no_builtin_user_errors_are_raised() -> None:
    """A ``raise ValueError(...)`` would escape the CLI's ``except Ltl2pddlError`` as a
    traceback; every such raise uses a project exception instead."""
    offenders = []
    for package in PACKAGES:
        for path in sorted(Path(package.__file__).parent.rglob("*.py")):
            relative = path.resolve().relative_to(ROOT).as_posix()
            offenders += [f"{relative}:{line}: raise {name}"
                          for line, name in _builtin_raises(path)
                          if (relative, name) not in BUILTIN_RAISE_ALLOWLIST]
    assert not offenders, "\n".join(offenders)


def test_unknown_name_reads_as_its_message_and_is_still_a_key_error() -> None:
    signature = RoomWorld().universe.signature
    assert isinstance(signature, Signature)
    with pytest.raises(KeyError) as caught:
        signature.predicate("Visitd")
    assert isinstance(caught.value, UnknownName)
    assert str(caught.value).startswith("unknown predicate 'Visitd'")  # no repr quotes around


def test_missing_and_unreadable_inputs_name_the_path(tmp_path: Path) -> None:
    missing = tmp_path / "nope.json"
    with pytest.raises(FileNotFoundError, match="nope.json: no such file") as caught:
        load_model(missing)
    assert isinstance(caught.value, Ltl2pddlError)
    with pytest.raises(UnreadableFile, match="is a folder, not a file"):
        load_model(tmp_path)


def test_formula_errors_are_input_errors() -> None:
    with pytest.raises(InputError):
        parse_formula("F (Visited(r3)", RoomWorld().universe)


@pytest.fixture
def names_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI's engine check by name only: asking UP's factory whether an engine is
    installed imports every engine package, and some start processes at import; these
    tests are about how errors are reported, not about installed engines."""
    monkeypatch.setattr(registry, "require", registry.engine)


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("ltl2pddl: error: ")
    return lines[0].removeprefix("ltl2pddl: error: ")


def test_cli_reports_a_missing_model_in_one_line(tmp_path: Path, names_only: None,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "model.json"
    assert main(["solve", "--model", str(missing), "--formula", "F Visited(r3)"]) == 2
    assert _one_error_line(capsys) == f"{missing}: no such file"


def test_cli_reports_an_unknown_planner_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--domain", "room", "--formula", "F Visited(r3)",
                 "--planner", "lama9000"]) == 2
    assert _one_error_line(capsys).startswith("unknown planner 'lama9000'; choose one of ")


@pytest.mark.parametrize(("args", "message"), [
    (["learn", "--domain", "nope", "--out", "{tmp}"], "unknown domain 'nope'; known: "),
    (["learn", "--domain", "room", "--layout", "nope", "--out", "{tmp}"],
     "unknown room layout 'nope'; known layouts: "),
])
def test_cli_reports_unknown_names_in_one_line(args: list[str], message: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main([a.format(tmp=tmp_path) for a in args]) == 2
    assert _one_error_line(capsys).startswith(message)
    assert not any(tmp_path.iterdir())


def test_cli_reports_a_malformed_formula_without_a_traceback(
    names_only: None, capsys: pytest.CaptureFixture[str]
) -> None:
    """One report; the lines after it are the formula with a caret under the mistake."""
    assert main(["run", "--domain", "room", "--formula", "F (Visited(r3)"]) == 2
    err = capsys.readouterr().err
    first, *caret = err.splitlines()
    assert first.startswith("ltl2pddl: error: ") and "position 14" in first
    assert caret == ["  F (Visited(r3)", "                ^"]
    assert "Traceback" not in err


@pytest.mark.parametrize("bug", [ZeroDivisionError("division by zero"),
                                 ValueError("an internal invariant"),
                                 KeyError("internal")])
def test_cli_lets_a_bug_keep_its_traceback(bug: Exception, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Only project errors are reported as user errors; a builtin escaping from inside is a
    bug, and hiding it behind one line would hide where it happened."""
    import ltl2pddl.app.domains

    def broken(name: str) -> None:
        raise bug

    monkeypatch.setattr(ltl2pddl.app.domains, "domain", broken)
    with pytest.raises(type(bug)):
        main(["learn", "--out", str(tmp_path / "out"), "--quiet"])
    assert "error:" not in capsys.readouterr().err
