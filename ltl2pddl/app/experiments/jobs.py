"""A sweep as independent jobs: each a pure function of its parameters and seed, each
result written once, atomically, so an interrupted sweep resumes where it stopped.

A job's result is a list of CSV rows in ``<out>/jobs/<key>.csv``, and its wall time goes
beside it (``<key>.seconds``, gathered into ``<out>/timings.csv``): rows hold no clock
readings, so that they are a pure function of the job. Its parameters go beside it too
(``<key>.json``): a later sweep into the same folder with other parameters under the same
key is refused instead of reusing the file. A job whose file exists
is finished and is not run again; a job killed half-way leaves no file (the write is
atomic), so it runs again from its start, and since it is a pure function of its
parameters the rows it then writes are those it would have written the first time. The
sweep's combined CSV is assembled from the job files in the sweep's own job order, so it
is byte for byte the same however the sweep was interrupted, resumed or parallelised.

Jobs run on a backend (``ltl2pddl.backends``): spawned local worker processes by
default (``workers=1`` runs them in-process, which is what tests and debuggers want), or
Ray tasks. A job whose worker dies is retried; one that fails for good is named at the
end, after the others have run.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from tqdm import tqdm

from ltl2pddl.app.interrupts import raise_if_interrupted
from ltl2pddl.backends import RETRIES, Backend, JobsFailed, Resources, stateless
from ltl2pddl.backends.base import ONE_CPU
from ltl2pddl.backends.local import LocalBackend
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_text

Row = Mapping[str, Any]

_KEY = re.compile(r"^[A-Za-z0-9_.=+-]+$")


class Job(Protocol):
    """What the runner needs of a job: a key naming its file, and its parameters."""

    @property
    def key(self) -> str: ...


@dataclass(frozen=True)
class SweepResult:
    ran: int
    """Jobs run by this call."""
    skipped: int
    """Jobs already finished by an earlier call (their files existed)."""
    csv: Path
    """The combined CSV of every job, in job order."""


def job_file(out: Path, job: Job) -> Path:
    key = job.key
    if not _KEY.match(key):
        raise InputError(f"job key {key!r} is not a safe file name (letters, digits, _.=+-)")
    return out / "jobs" / f"{key}.csv"


def parameters_file(out: Path, job: Job) -> Path:
    return job_file(out, job).with_suffix(".json")


def parameters_text(job: Job) -> str:
    """The job's parameters as JSON: what its rows are a function of."""
    fields: dict[str, Any] = {}
    if dataclasses.is_dataclass(job) and not isinstance(job, type):
        fields = dataclasses.asdict(job)
    return json.dumps({"key": job.key, **fields}, sort_keys=True, indent=1) + "\n"


def finished(out: Path, job: Job) -> bool:
    """Has ``job`` written its rows into ``out``? A job file written with other parameters
    under the same key (``--quick`` into the full sweep's folder, another
    ``--train-steps``) is refused, naming what differs: reusing it would mix two sweeps
    silently. A job file without a parameters file is from before they were recorded,
    and counts as finished."""
    if not job_file(out, job).exists():
        return False
    recorded = parameters_file(out, job)
    if not recorded.exists():
        return True
    try:
        then = json.loads(recorded.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{recorded} is unreadable ({exc}); delete it and "
                         f"{job_file(out, job).name} to run the job again") from None
    now = json.loads(parameters_text(job))
    differ = sorted(k for k in set(then) | set(now) if then.get(k) != now.get(k))
    if differ:
        changes = ", ".join(f"{k} {then.get(k)!r} then, {now.get(k)!r} now" for k in differ)
        raise InputError(
            f"{job_file(out, job)} was written by a sweep with other parameters ({changes}); "
            f"use another --out for this sweep, or delete {out / 'jobs'} to start over")
    return True


def rows_to_csv(rows: Sequence[Row], columns: Sequence[str] | None = None) -> str:
    """CSV text with a header; columns in first-seen order unless given."""
    names = list(columns) if columns is not None else list(dict.fromkeys(
        name for row in rows for name in row))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, names, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def run_sweep(jobs: Sequence[Job], run: Callable[[Any], Sequence[Row]], out: Path,
              combined: str = "results.csv", workers: int = 2, progress: bool = True,
              description: str = "jobs", backend: Backend | None = None,
              resources: Resources = ONE_CPU, retries: int = RETRIES) -> SweepResult:
    """Run every job not yet finished on ``backend`` (``workers`` local processes by
    default), writing its rows as soon as it is done; then write ``out/combined`` from
    all the job files.

    ``run`` must be picklable (module level) and pure: its rows depend on the job alone.
    A job whose worker died runs again, up to ``retries`` times; a job that still fails,
    or raises, is reported at the end (``JobsFailed``, naming each and why) after every
    other job has run, and the next call runs only what is missing. A KeyboardInterrupt
    (Ctrl-C, or SIGTERM through the command line's handler) stops the workers; the jobs
    finished so far keep their files, and the next call resumes.
    """
    if workers < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    keys = [job.key for job in jobs]
    if len(set(keys)) != len(keys):
        duplicate = next(k for k in keys if keys.count(k) > 1)
        raise InputError(f"two jobs share the key {duplicate!r}")
    todo = [job for job in jobs if not finished(out, job)]
    chosen = backend if backend is not None else LocalBackend(workers)
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc=description,
               disable=not progress, unit="job")
    failures = []
    try:
        for outcome in chosen.run(stateless(run), todo, resources=resources, retries=retries):
            job = todo[outcome.index]
            if not outcome.ok:
                failures.append((job.key, outcome))
                bar.set_postfix(failed=len(failures))
                continue
            path = job_file(out, job)
            atomic_write_text(path.with_suffix(".seconds"), f"{outcome.seconds:.2f}\n",
                              overwrite=True)
            atomic_write_text(parameters_file(out, job), parameters_text(job), overwrite=True)
            atomic_write_text(path, rows_to_csv(outcome.value or ()),  # last: "finished"
                              overwrite=True)
            bar.update()
            raise_if_interrupted()
    finally:
        bar.close()
    if failures:
        raise JobsFailed(failures, len(jobs),
                         f"The {len(jobs) - len(failures)} other jobs are kept in "
                         f"{out / 'jobs'}; run the same command again to retry the failed "
                         "ones.")
    target = out / combined
    atomic_write_text(target, combine(out, jobs), overwrite=True)
    atomic_write_text(target.with_name(target.stem + "_timings.csv"), timings(out, jobs),
                      overwrite=True)
    return SweepResult(len(todo), len(jobs) - len(todo), target)


def timings(out: Path, jobs: Sequence[Job]) -> str:
    """``key,seconds`` of every job, in job order (empty where a job ran before timings
    were kept)."""
    rows = []
    for job in jobs:
        clock = job_file(out, job).with_suffix(".seconds")
        rows.append({"job": job.key,
                     "seconds": clock.read_text().strip() if clock.exists() else ""})
    return rows_to_csv(rows, ("job", "seconds"))


def combine(out: Path, jobs: Sequence[Job]) -> str:
    """Every job's rows, in job order, under one header (the union of their columns)."""
    rows: list[dict[str, str]] = []
    for job in jobs:
        rows += read_rows(job_file(out, job))
    return rows_to_csv(rows)


