"""A sweep's folder after a user (or a full disk, or a copy) got at it: damaged job files
run again, saying which and why; files that cannot be the sweep's to replace are refused
before any job runs, each naming what to do. On a real quick sweep's folder."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from ltl2pddl.app.cli import main

SWEEP = ["experiments", "--quick", "--tasks", "1", "--parts", "baselines", "--quiet",
         "--workers", "1"]
"""Six baseline jobs on the Reacher twin, a few seconds."""


@pytest.fixture(scope="module")
def ref(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished sweep's folder, made once."""
    out = tmp_path_factory.mktemp("ref")
    assert main([*SWEEP, "--out", str(out)]) == 0
    return out


@pytest.fixture
def copy(ref: Path, tmp_path: Path) -> Path:
    out = tmp_path / "e"
    shutil.copytree(ref, out)
    return out


def job_csvs(out: Path) -> list[Path]:
    return sorted((out / "jobs").glob("*.csv"))


def same_results(out: Path, ref: Path) -> None:
    for name in ("baselines.csv", "summary.md"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name


def test_a_finished_folder_runs_nothing(copy: Path, ref: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*SWEEP, "--out", str(copy)]) == 0
    assert "baselines: 0 jobs run, 6 finished before" in capsys.readouterr().out
    same_results(copy, ref)


@pytest.mark.parametrize(("damage", "then"), [
    (lambda data: b"", "now its file is empty"),
    (lambda data: data[:len(data) // 2], "now its file is cut off in the middle of a row"),
    (lambda data: data.replace(b"\n", b"\n\xff", 1), "now its file is not UTF-8"),
    (lambda data: b"\n".join(data.split(b"\n")[:3]) + b"\n", "now 2 rows"),
])
def test_a_damaged_job_file_runs_again_and_the_sweep_says_why(
        copy: Path, ref: Path, capsys: pytest.CaptureFixture[str], damage: object,
        then: str) -> None:
    """Emptied (``: > file``), cut mid-row, not UTF-8, rows lost at a line end: each was
    counted as finished or crashed the report; each job runs again, and the results are
    the undamaged sweep's."""
    damaged = job_csvs(copy)[0]
    damaged.write_bytes(damage(damaged.read_bytes()))  # type: ignore[operator]
    assert main([*SWEEP, "--out", str(copy)]) == 0
    captured = capsys.readouterr()
    assert f"running job {damaged.stem} again: its file is not the one it wrote (16 rows " \
           f"then; {then}" in captured.err, captured.err
    assert "1 jobs run (1 of them again: damaged files), 5 finished before" in captured.out
    same_results(copy, ref)


@pytest.mark.parametrize(("content", "shown"), [("[]", "[]"), ("null", "null"),
                                                ('"a string"', '"a string"')])
def test_a_parameters_file_that_is_not_an_object_is_refused_before_any_job_runs(
        copy: Path, capsys: pytest.CaptureFixture[str], content: str, shown: str) -> None:
    missing = job_csvs(copy)[0]
    missing.unlink()  # a job that would run first
    parameters = job_csvs(copy)[-1].with_suffix(".json")
    parameters.write_text(content)
    assert main([*SWEEP, "--out", str(copy)]) == 2
    err = capsys.readouterr().err
    assert f"{parameters} holds {shown}, not a job's parameters (a JSON object); delete it " \
           f"and {parameters.with_suffix('.csv').name} to run the job again" in err, err
    assert not missing.exists(), "a job ran before the check"


def test_a_job_file_that_is_a_folder_is_refused(copy: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    folder = job_csvs(copy)[2]
    folder.unlink()
    folder.mkdir()
    assert main([*SWEEP, "--out", str(copy)]) == 2
    assert f"{folder} is not a file of job rows (a folder); remove it" in \
        capsys.readouterr().err


def test_a_jobs_file_where_the_folder_belongs_is_refused_before_anything_runs(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "e"
    out.mkdir()
    (out / "jobs").write_text("not a folder\n")
    assert main([*SWEEP, "--out", str(out)]) == 2
    assert f"{out / 'jobs'} is not a folder; the sweep keeps its job files in a folder" in \
        capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["jobs"]


def test_a_job_file_without_its_parameters_is_refused_unless_asked_for(
        copy: Path, ref: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Rows copied in from another sweep would end up in the summary."""
    unrecorded = job_csvs(copy)[1]
    unrecorded.with_suffix(".json").unlink()
    assert main([*SWEEP, "--out", str(copy)]) == 2
    assert f"{unrecorded} has no parameters file ({unrecorded.stem}.json): its rows may be " \
           "another sweep's" in capsys.readouterr().err
    assert main([*SWEEP, "--out", str(copy), "--reuse-unrecorded"]) == 0
    assert "0 jobs run, 6 finished before" in capsys.readouterr().out
    same_results(copy, ref)


def test_a_parameters_file_from_before_checksums_is_checked_for_whole_rows(
        copy: Path, ref: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Sweeps written before the record are resumed: their rows are used if they read back
    whole, and run again if not."""
    for path in job_csvs(copy):
        parameters = path.with_suffix(".json")
        old = json.loads(parameters.read_text())
        del old["rows"], old["sha256"]
        parameters.write_text(json.dumps(old))
    assert main([*SWEEP, "--out", str(copy)]) == 0
    assert "0 jobs run, 6 finished before" in capsys.readouterr().out
    cut = job_csvs(copy)[3]
    cut.write_bytes(cut.read_bytes()[:-7])
    assert main([*SWEEP, "--out", str(copy)]) == 0
    captured = capsys.readouterr()
    assert f"running job {cut.stem} again: its file is cut off in the middle of a row" in \
        captured.err
    same_results(copy, ref)


def test_domains_needs_a_value(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--domains`` with nothing after it once ran every domain's full sweep."""
    with pytest.raises(SystemExit) as stopped:
        main(["experiments", "--domains", "--out", str(tmp_path / "e")])
    assert stopped.value.code == 2
    assert "--domains: expected at least one argument" in capsys.readouterr().err


def test_a_damaged_combined_csv_is_named_by_the_report_and_rebuilt_by_the_sweep(
        copy: Path, ref: Path, capsys: pytest.CaptureFixture[str]) -> None:
    combined = copy / "baselines.csv"
    lines = combined.read_bytes().split(b"\n")
    combined.write_bytes(b"\n".join(lines[:24]) + b"\n" + lines[24][:20] + b"\n")
    assert main(["experiments", "--report-only", "--out", str(copy)]) == 2
    assert f"{combined}, line 25: not a whole row" in capsys.readouterr().err
    assert main([*SWEEP, "--out", str(copy)]) == 0
    same_results(copy, ref)
