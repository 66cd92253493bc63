"""Sweeps as jobs: each result written once, a resumed sweep equal to an uninterrupted one."""

from __future__ import annotations

import os
import random
import signal
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from ltl2pddl.app.experiments.jobs import job_file, run_sweep
from ltl2pddl.app.interrupts import signals_as_exceptions
from ltl2pddl.errors import InputError


@dataclass(frozen=True)
class Draw:
    """A toy job: a few numbers from its own seed."""

    name: str
    seed: int

    @property
    def key(self) -> str:
        return f"{self.name}_seed={self.seed}"


def draws(job: Draw) -> list[dict[str, object]]:
    rng = random.Random(job.seed)
    return [{"job": job.key, "step": k, "value": round(rng.random(), 6)} for k in range(3)]


JOBS = [Draw(name, seed) for name in ("a", "b") for seed in range(4)]


class InterruptAt:
    """``draws``, but Ctrl-C arrives while the ``n``th job runs."""

    def __init__(self, n: int) -> None:
        self.n, self.calls = n, 0

    def __call__(self, job: Draw) -> list[dict[str, object]]:
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return draws(job)


def test_a_sweep_writes_every_job_and_combines_them_in_job_order(tmp_path: Path) -> None:
    result = run_sweep(JOBS, draws, tmp_path, workers=1, progress=False)
    assert (result.ran, result.skipped) == (8, 0)
    lines = result.csv.read_text().splitlines()
    assert lines[0] == "job,step,value" and len(lines) == 1 + 8 * 3
    assert [line.split(",")[0] for line in lines[1::3]] == [j.key for j in JOBS]
    parallel = run_sweep(JOBS, draws, tmp_path / "parallel", workers=2, progress=False)
    assert parallel.csv.read_bytes() == result.csv.read_bytes()


def test_an_interrupted_sweep_resumes_and_gives_the_same_csv(tmp_path: Path) -> None:
    whole = run_sweep(JOBS, draws, tmp_path / "whole", workers=1, progress=False)
    out = tmp_path / "interrupted"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(JOBS, InterruptAt(4), out, workers=1, progress=False)
    finished = sorted(p.name for p in (out / "jobs").glob("*.csv"))
    assert finished == sorted(f"{j.key}.csv" for j in JOBS[:3])  # no half-written file
    assert not (out / "results.csv").exists()
    again = InterruptAt(0)  # never interrupts; counts what it runs
    resumed = run_sweep(JOBS, again, out, workers=1, progress=False)
    assert (resumed.ran, resumed.skipped, again.calls) == (5, 3, 5)
    assert resumed.csv.read_bytes() == whole.csv.read_bytes()
    timings = (out / "results_timings.csv").read_text().splitlines()
    assert timings[0] == "job,seconds" and [t.split(",")[0] for t in timings[1:]] == [
        j.key for j in JOBS] and all(float(t.split(",")[1]) >= 0 for t in timings[1:])


def test_job_keys_must_be_file_names_and_unique(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not a safe file name"):
        job_file(tmp_path, Draw("../up", 0))
    with pytest.raises(InputError, match="share the key 'a_seed=0'"):
        run_sweep([Draw("a", 0), Draw("a", 0)], draws, tmp_path, progress=False)


def swallowing(job: Draw) -> list[dict[str, object]]:
    """``draws``, where a Ctrl-C lands in code that drops its exception, as Python does in
    an at-fork hook or a ``__del__`` ("Exception ignored in ...")."""
    if job.seed == 1:
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)  # the handler runs here, at once
        except KeyboardInterrupt:
            pass
    return draws(job)


def test_a_ctrl_c_whose_exception_was_swallowed_still_stops_the_sweep(tmp_path: Path) -> None:
    with signals_as_exceptions() as received, pytest.raises(KeyboardInterrupt):
        run_sweep(JOBS, swallowing, tmp_path, workers=1, progress=False)
    assert received == [signal.SIGINT]
    finished = sorted(p.stem for p in (tmp_path / "jobs").glob("*.csv"))
    assert finished == ["a_seed=0", "a_seed=1"]  # the job it landed in, and no other


def test_the_pybullet_subset_is_the_twins_first_tasks_and_seed() -> None:
    from dataclasses import replace

    from ltl2pddl.app.experiments import sweep

    options = sweep.SweepOptions(seed=4)
    physical = sweep.physical_baseline_jobs(options)
    assert {(j.domain, j.task, j.seed, j.physics) for j in physical} == {
        (d, t, 4, True) for d in ("reacher", "blocks") for t in range(3)}
    assert len(physical) == 2 * 3 * 3 * 2  # domains, families, tasks, methods
    assert not {j.key for j in physical} & {j.key for j in sweep.baseline_jobs(options)}
    ours = sweep.physical_ours_jobs(options)
    assert {(j.domain, j.evaluated, j.physics) for j in ours} == {
        ("reacher", 3, True), ("blocks", 3, True)}
    assert sorted(j.budgets[0] for j in ours) == sorted(2 * options.budgets)  # one per job
    assert sweep.physical_domains(replace(options, domains=("room",))) == ()
    with pytest.raises(InputError, match="--physical-tasks must be between 0 and --tasks"):
        sweep.check(replace(options, physical_tasks=21))


@dataclass(frozen=True)
class Sized:
    """A toy job whose key leaves out one of its parameters, as the sweep's keys leave out
    the training budget."""

    seed: int
    steps: int

    @property
    def key(self) -> str:
        return f"sized_seed={self.seed}"


def sized(job: Sized) -> list[dict[str, object]]:
    return [{"seed": job.seed, "steps": job.steps}]


def test_a_job_file_of_a_sweep_with_other_parameters_is_refused_not_reused(
        tmp_path: Path) -> None:
    """``--quick`` into the full sweep's folder, or another ``--train-steps``, would
    otherwise pass the old rows off as the new sweep's."""
    assert run_sweep([Sized(0, 1000)], sized, tmp_path, workers=1, progress=False).ran == 1
    again = run_sweep([Sized(0, 1000)], sized, tmp_path, workers=1, progress=False)
    assert (again.ran, again.skipped) == (0, 1)
    with pytest.raises(InputError, match=r"steps 1000 then, 20000 now.*another --out"):
        run_sweep([Sized(0, 20000)], sized, tmp_path, workers=1, progress=False)
    assert (tmp_path / "jobs" / "sized_seed=0.csv").read_text().splitlines()[1] == "0,1000"
    # A job file without its parameters may be another sweep's: used only on request.
    (tmp_path / "jobs" / "sized_seed=0.json").unlink()
    with pytest.raises(InputError, match=r"has no parameters file .*--reuse-unrecorded"):
        run_sweep([Sized(0, 20000)], sized, tmp_path, workers=1, progress=False)
    assert run_sweep([Sized(0, 20000)], sized, tmp_path, workers=1, progress=False,
                     reuse_unrecorded=True).ran == 0


def test_a_recorded_ctrl_c_does_not_stop_the_work_after_its_command(tmp_path: Path) -> None:
    """The record of a swallowed signal belongs to its command: a sweep started after
    an interrupted one, in the same Python process, runs."""
    with signals_as_exceptions(), pytest.raises(KeyboardInterrupt):
        run_sweep(JOBS, swallowing, tmp_path / "first", workers=1, progress=False)
    assert run_sweep(JOBS, draws, tmp_path / "then", workers=1, progress=False).ran == len(JOBS)
