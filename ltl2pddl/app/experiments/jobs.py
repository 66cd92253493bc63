"""A sweep as independent jobs: each a pure function of its parameters and seed, each
result written once, atomically, so an interrupted sweep resumes where it stopped.

A job's result is a list of CSV rows in ``<out>/jobs/<key>.csv``, and its wall time goes
beside it (``<key>.seconds``, gathered into ``<out>/timings.csv``): rows hold no clock
readings, so that they are a pure function of the job. Its parameters go beside it too
(``<key>.json``), with the number of rows and the checksum of the file it wrote: a later
sweep into the same folder with other parameters under the same key is refused instead
of reusing the file, and a job is finished only if its file is what it wrote (an emptied
or truncated file runs again, and the sweep says which and why). A job file without a
parameters file may be another sweep's, and is refused unless ``reuse_unrecorded``.
A job killed half-way leaves no file (the write is atomic), so it runs again from its
start, and since it is a pure function of its parameters the rows it then writes are
those it would have written the first time. The sweep's combined CSV is assembled from
the job files in the sweep's own job order, so it is byte for byte the same however the
sweep was interrupted, resumed or parallelised.

Jobs run on a backend (``ltl2pddl.backends``): spawned local worker processes by
default (``workers=1`` runs them in-process, which is what tests and debuggers want), or
Ray tasks. A job whose worker dies is retried; one that fails for good is named at the
end, after the others have run.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import hashlib
import io
import json
import re
import sys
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
class Rerun:
    """A job whose file was there but is not what the job wrote: it runs again."""

    key: str
    reason: str


@dataclass(frozen=True)
class SweepResult:
    ran: int
    """Jobs run by this call."""
    skipped: int
    """Jobs already finished by an earlier call (their files existed)."""
    csv: Path
    """The combined CSV of every job, in job order."""
    rerun: tuple[Rerun, ...] = ()
    """Jobs among those run whose files were damaged."""


RECORD_FIELDS = ("rows", "sha256")
"""What a parameters file records of the job file written beside it, besides the job's
parameters."""


def job_file(out: Path, job: Job) -> Path:
    key = job.key
    if not _KEY.match(key):
        raise InputError(f"job key {key!r} is not a safe file name (letters, digits, _.=+-)")
    return out / "jobs" / f"{key}.csv"


def parameters_file(out: Path, job: Job) -> Path:
    return job_file(out, job).with_suffix(".json")


def parameters_text(job: Job, record: Mapping[str, Any] | None = None) -> str:
    """The job's parameters as JSON: what its rows are a function of; with ``record``
    (``RECORD_FIELDS``), what it wrote."""
    fields: dict[str, Any] = {}
    if dataclasses.is_dataclass(job) and not isinstance(job, type):
        fields = dataclasses.asdict(job)
    return json.dumps({"key": job.key, **fields, **(record or {})}, sort_keys=True,
                      indent=1) + "\n"


def checksum(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def check_folder(out: Path) -> None:
    """Refuse, before any job runs, a sweep folder whose ``jobs`` is not a folder."""
    jobs = out / "jobs"
    if (jobs.exists() or jobs.is_symlink()) and not jobs.is_dir():
        raise InputError(f"{jobs} is not a folder; the sweep keeps its job files in a folder "
                         f"of that name: move it away, or use another --out")


def to_run(out: Path, jobs: Sequence[Job], reuse_unrecorded: bool = False
           ) -> tuple[list[Job], list[Rerun]]:
    """The jobs that must run (not finished, or their files damaged), and why the damaged
    ones run again. Files that cannot be the sweep's to overwrite (a folder where a job
    file belongs, a parameters file that is not a job's) are refused here, before any job
    runs, each with what to do."""
    check_folder(out)
    todo: list[Job] = []
    again: list[Rerun] = []
    for job in jobs:
        state = _state(out, job, reuse_unrecorded)
        if state is True:
            continue
        todo.append(job)
        if isinstance(state, str):
            again.append(Rerun(job.key, state))
    return todo, again


def finished(out: Path, job: Job, reuse_unrecorded: bool = False) -> bool:
    """Has ``job`` written its rows into ``out``, and are they still what it wrote?"""
    return _state(out, job, reuse_unrecorded) is True


def _state(out: Path, job: Job, reuse_unrecorded: bool) -> bool | str:
    """True if the job is finished; False if it has no file; else why its file is damaged
    (it runs again). A file written with other parameters under the same key
    (``--quick`` into the full sweep's folder, another ``--train-steps``) is refused,
    naming what differs: reusing it would mix two sweeps silently."""
    path = job_file(out, job)
    if not path.exists() and not path.is_symlink():
        return False
    if not path.is_file():
        raise InputError(f"{path} is not a file of job rows ({_kind(path)}); remove it, and "
                         f"the job runs again")
    recorded = parameters_file(out, job)
    if not recorded.exists():
        if not reuse_unrecorded:
            raise InputError(
                f"{path} has no parameters file ({recorded.name}): its rows may be another "
                f"sweep's; delete it to run the job again, or pass --reuse-unrecorded to use "
                f"it as it is")
        return _whole(path)
    then = _recorded_parameters(recorded, path)
    now = json.loads(parameters_text(job))
    keys = (set(then) | set(now)) - set(RECORD_FIELDS)
    differ = sorted(k for k in keys if then.get(k) != now.get(k))
    if differ:
        changes = ", ".join(f"{k} {then.get(k)!r} then, {now.get(k)!r} now" for k in differ)
        raise InputError(
            f"{path} was written by a sweep with other parameters ({changes}); "
            f"use another --out for this sweep, or delete {out / 'jobs'} to start over")
    if "sha256" not in then:  # recorded before checksums were
        return _whole(path)
    data = path.read_bytes()
    if checksum(data) == then["sha256"]:
        return True
    read = _whole(path)
    detail = read if isinstance(read, str) else f"{_row_count(data)} rows"
    return f"its file is not the one it wrote ({then.get('rows')} rows then; now {detail})"


def _kind(path: Path) -> str:
    if path.is_symlink() and not path.exists():
        return "a dangling link"
    return "a folder" if path.is_dir() else "not a regular file"


def _recorded_parameters(recorded: Path, path: Path) -> dict[str, Any]:
    fix = f"delete it and {path.name} to run the job again"
    if not recorded.is_file():
        raise InputError(f"{recorded} is not a file of job parameters ({_kind(recorded)}); "
                         f"{fix}")
    try:
        then = json.loads(recorded.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{recorded} is unreadable ({exc}); {fix}") from None
    if not isinstance(then, dict):
        raise InputError(f"{recorded} holds {json.dumps(then)[:40]}, not a job's parameters "
                         f"(a JSON object); {fix}")
    return then


def _whole(path: Path) -> bool | str:
    """True if ``path`` reads back as whole CSV rows: UTF-8, a header, every row as wide
    as it and ended by a newline; else what is wrong."""
    data = path.read_bytes()
    if not data:
        return "its file is empty"
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        return f"its file is not UTF-8 (byte {exc.start})"
    if not text.endswith("\n"):
        return "its file is cut off in the middle of a row"
    table = list(csv.reader(io.StringIO(text, newline="")))
    width = len(table[0]) if table else 0
    for number, row in enumerate(table[1:], start=2):
        if len(row) != width:
            return f"its line {number} has {len(row)} fields, the header {width}"
    return True


def _row_count(data: bytes) -> int:
    text = data.decode("utf-8", "replace")
    return max(0, len(list(csv.reader(io.StringIO(text, newline="")))) - 1)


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
              resources: Resources = ONE_CPU, retries: int = RETRIES,
              reuse_unrecorded: bool = False) -> SweepResult:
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
    todo, again = to_run(out, jobs, reuse_unrecorded)
    for rerun in again:
        print(f"ltl2pddl: running job {rerun.key} again: {rerun.reason}", file=sys.stderr)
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
            rows = outcome.value or ()
            text = rows_to_csv(rows)
            record = {"rows": len(rows), "sha256": checksum(text.encode("utf-8"))}
            atomic_write_text(path.with_suffix(".seconds"), f"{outcome.seconds:.2f}\n",
                              overwrite=True)
            atomic_write_text(parameters_file(out, job), parameters_text(job, record),
                              overwrite=True)
            atomic_write_text(path, text, overwrite=True)  # last: "finished"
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
    return SweepResult(len(todo), len(jobs) - len(todo), target, tuple(again))


def timings(out: Path, jobs: Sequence[Job]) -> str:
    """``key,seconds`` of every job, in job order (empty where a job ran before timings
    were kept)."""
    rows = []
    for job in jobs:
        clock = job_file(out, job).with_suffix(".seconds")
        seconds = ""
        with contextlib.suppress(OSError, UnicodeDecodeError):
            seconds = clock.read_text(encoding="utf-8").strip()
        rows.append({"job": job.key, "seconds": seconds})
    return rows_to_csv(rows, ("job", "seconds"))


def combine(out: Path, jobs: Sequence[Job]) -> str:
    """Every job's rows, in job order, under one header (the union of their columns)."""
    rows: list[dict[str, str]] = []
    for job in jobs:
        rows += read_rows(job_file(out, job))
    return rows_to_csv(rows)


