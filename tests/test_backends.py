"""The local backend: every job yields one outcome, a worker's death is pinned on its job,
which runs again, and a sweep with failed jobs names them after running the rest."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from ltl2pddl.app.experiments.jobs import job_file, run_sweep
from ltl2pddl.backends import JobsFailed, Resources, backend
from ltl2pddl.backends.local import LocalBackend
from ltl2pddl.errors import InputError, UnknownName
from tests.jobs_for_backends import (
    DieOnce,
    FailFor,
    MakeWarm,
    Numbered,
    always_die,
    square_unless_three,
    where,
)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_job_that_raises_comes_back_with_its_traceback_and_the_rest_finish(
        workers: int) -> None:
    outcomes = sorted(LocalBackend(workers).run(square_unless_three, list(range(6))),
                      key=lambda o: o.index)
    assert [o.value for o in outcomes] == [0, 1, 4, None, 16, 25]
    bad = outcomes[3]
    assert not bad.ok and bad.attempts == 1  # raising again would be the same: no retry
    assert "ValueError: three is not allowed here" in (bad.error or "")


def test_a_killed_worker_is_replaced_and_its_job_runs_again(tmp_path: Path) -> None:
    outcomes = sorted(LocalBackend(2).run(DieOnce(tmp_path, 2), list(range(5))),
                      key=lambda o: o.index)
    assert [o.value for o in outcomes] == [100, 101, 102, 103, 104]
    assert [o.attempts for o in outcomes] == [1, 1, 2, 1, 1]
    assert (tmp_path / "died-2").exists()


def test_a_job_whose_worker_always_dies_fails_after_its_retries_naming_the_signal() -> None:
    (outcome,) = LocalBackend(2).run(always_die, [7], retries=1)
    assert not outcome.ok and outcome.attempts == 2
    assert outcome.error == f"its worker process was killed by {signal.SIGKILL.name} " \
        "(out of memory?)"


def test_the_warm_state_is_built_once_per_worker(tmp_path: Path) -> None:
    outcomes = list(LocalBackend(2).run(where, list(range(12)), setup=MakeWarm(tmp_path)))
    assert sorted(o.value[0] for o in outcomes if o.value) == list(range(12))
    pids = {o.value[1] for o in outcomes if o.value}
    setups = {p.name: p.read_text().count("setup") for p in tmp_path.glob("setup-*")}
    # A worker may finish its setup after the other has taken every job: it then holds a
    # setup but served nothing. Every worker that served built its state exactly once.
    assert {f"setup-{pid}" for pid in pids} <= set(setups) and len(setups) <= 2
    assert set(setups.values()) == {1}


def test_failed_jobs_are_named_at_the_end_and_a_second_run_retries_only_them(
        tmp_path: Path) -> None:
    jobs = [Numbered(name, seed) for name in ("a", "b", "c") for seed in (0, 1)]
    bad = tmp_path / "bad.txt"
    bad.write_text("b")
    out = tmp_path / "sweep"
    with pytest.raises(JobsFailed) as caught:
        run_sweep(jobs, FailFor(bad), out, workers=2, progress=False)
    message = str(caught.value)
    assert message.startswith("2 of 6 jobs failed:")
    assert "b_seed=0: RuntimeError: b is broken" in message
    assert "run the same command again to retry the failed ones" in message
    assert [job_file(out, j).exists() for j in jobs] == [True, True, False, False, True, True]
    assert not (out / "results.csv").exists()
    bad.write_text("")
    again = run_sweep(jobs, FailFor(bad), out, workers=2, progress=False)
    assert (again.ran, again.skipped) == (2, 4)
    whole = run_sweep(jobs, FailFor(bad), tmp_path / "whole", workers=1, progress=False)
    assert again.csv.read_bytes() == whole.csv.read_bytes()


def test_bad_backend_arguments_are_refused_by_name() -> None:
    with pytest.raises(UnknownName, match="unknown backend 'slurm'; choose one of local, ray"):
        backend("slurm")
    with pytest.raises(InputError, match="workers must be a whole number of at least 1"):
        LocalBackend(0)
    with pytest.raises(InputError, match="retries must be a whole number"):
        list(LocalBackend(1).run(where, [1], retries=-1))
    with pytest.raises(InputError, match="a job needs a positive number of CPUs"):
        Resources(cpus=0)


def test_without_ray_the_ray_backend_says_how_to_install_it(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    from ltl2pddl.backends import BackendUnavailable

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now fails, as uninstalled
    with pytest.raises(BackendUnavailable, match=r"pip install 'ltl2pddl\[ray\]'"):
        backend("ray")


def test_the_command_line_names_the_failed_jobs_and_exits_3(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
        tmp_path: Path) -> None:
    from ltl2pddl.app.cli import main
    from ltl2pddl.app.experiments import sweep
    from ltl2pddl.backends import Outcome

    def failing(options: object) -> None:
        raise JobsFailed([("qrm_seed=0", Outcome(0, None, "its worker process was killed "
                                                 "by SIGKILL (out of memory?)", 3))], 14)

    monkeypatch.setattr(sweep, "run", failing)
    assert main(["experiments", "--quick", "--out", str(tmp_path)]) == 3
    err = capsys.readouterr().err
    assert err.startswith("ltl2pddl: error: 1 of 14 jobs failed:\n")
    assert "qrm_seed=0 (after 3 attempts): its worker process was killed by SIGKILL" in err
