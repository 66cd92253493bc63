"""The learning sweep on PDDL domains: the price of learning, every learner judged alike.

``ltl2pddl bench learning`` runs it for the tests' PDDL domains (and, with ``--ipc DIR``, the
IPC domain folders); it writes ``learning-pddl.csv`` (a row per domain, K, seed and
learner) and ``learning-pddl.md`` (aggregated over the seeds, with a reading per domain).

Protocol.

* Domains: the tests' ``blocks, porter, lift, transport, doors`` (``tests/pddl/``); their
  problems come from ``tests/pddl_problems.py``'s ``suite(domain, seed)``, six per seed,
  smallest first, loaded by file path (``pddl_goals.load_test_problems``: package code does
  not import ``tests``). An IPC folder (rows ``ipc/<name>``) gives its first six problem
  files by name, the same for every seed.
* Training data, for each K in ``walks`` (5, 10, 20, 50, 100) and seed s: K random walks of
  100 steps (``skills.pddl.world.random_walk_dataset``, failed operators included) on each of
  the first three problems, the walks on problem i seeded ``1000 s + i``. A walk's steps do
  not depend on how many walks follow it (one generator, drawn walk after walk), so the
  walks are drawn once for the largest K and each K takes the first K of them: the data of
  a smaller K is exactly what ``random_walk_dataset(problem, K, 100, seed)`` gives, and a
  prefix of the larger K's. The very same datasets go to every learner.
* Learners: ``lnn`` (ours, ``learn_model(method="lnn")``), ``lnn-unsafe`` (the same with
  ``safe=False``: completion restores positive conditions only), ``intersect`` (the
  cluster-and-intersect baseline) and, with ``--peers``, ``sam`` and ``macq``
  (``learning_peers.learn_domain``, in their own venv; a ``PeerFailed`` is the row's
  ``failed: reason``). Learning time is wall time around the call, a peer's process
  included.
* One evaluator (``learned_domain_eval``) for all of them, from the learned domain's PDDL
  text (ours exported by ``pddl_writer`` first): (a) plans: each of the six problems is read
  with the learned domain, solved by Fast Downward (60 s) and the plan, mapped to the true
  actions, validated by UP on the true domain and problem: found and valid; an invalid plan
  is named by its first failing step; (b) held-out successor accuracy on 5 walks of 100 steps
  per training problem seeded ``held_out_seed(1000 s + i)``: the fraction of transitions
  (s, a, s') for which the learned domain allows exactly s' (s unchanged where a is
  inapplicable). Identical learned texts (lnn and lnn-unsafe often agree; a learner may
  learn the same at two K) are evaluated once per domain and seed.

* Noise (``--noise atoms=R,failures=R``, optional): the training data of every K are
  corrupted by ``ltl2pddl.data.noise.with_noise`` (each observed state's atoms flipped at
  rate ``atoms``, successes recorded as failed at rate ``failures``), seeded by the walks'
  seed; the held-out walks and the problems stay clean, since the question is whether the
  domain learned from noisy data plans validly in the true world. Every learner gets the
  same noisy data; one that refuses it gives a ``failed: reason`` row.

Reading. Per domain, the first K from which each learner is *safe*, no invalid plan on any
seed (a learner that finds no plan is safe, and says so by its "found"), and every unsafe
plan by domain, K, seed, problem and first failing step.
"""

from __future__ import annotations

import csv
import importlib
import io
import multiprocessing
import os
import statistics
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app.bench.learned_domain_eval import (
    LearnedDomain,
    PlanOutcome,
    TrueProblem,
    Unreadable,
    domain_size,
    exported_domain,
    for_problem,
    pair,
    plan_outcome,
    successor_accuracy,
)
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, Ltl2pddlError, UnknownName
from ltl2pddl.io.files import atomic_write_text

if TYPE_CHECKING:  # unified-planning is imported by the functions that use it
    from unified_planning.model import Problem

__all__ = ["LEARNERS", "OURS", "PEERS", "TEST_DOMAINS", "WALKS", "Case",
           "Evaluation", "LearnerFailed", "Noise", "Row", "SweepOptions", "collect", "evaluate",
           "held_out_data", "ipc_case", "learn", "markdown", "prefix", "readings",
           "ready_peers", "rows_csv", "run_sweep", "by_k", "suite_case", "sweep_case", "table_line",
           "training_data", "write"]

TEST_DOMAINS = ("blocks", "porter", "lift", "transport", "doors")
"""The tests' PDDL domains our reader accepts (``tests/pddl_problems.py``'s ``DOMAINS``)."""
OURS = ("lnn", "lnn-unsafe", "intersect")
PEERS = ("sam", "macq")
LEARNERS = OURS + PEERS
WALKS = (5, 10, 20, 50, 100)
STEPS = 100
TRAINING_PROBLEMS = 3
HELD_OUT_WALKS = 5
PROBLEMS = 6
"""Problems planned on per domain and seed: a test suite's six, an IPC folder's first six."""
OUTPUT = "learning-pddl"
SHOWN_UNSAFE = 3
"""Unsafe plans the table's reading names per domain and learner; the CSV has them all."""
WORKERS = min(2, os.cpu_count() or 1)
CSV_FIELDS = ("domain", "walks", "seed", "learner", "problems", "found", "valid",
              "accuracy", "held_out_transitions", "training_transitions", "learn_seconds",
              "actions", "literals", "status", "unsafe")


@dataclass(frozen=True)
class SweepOptions:
    """What ``run_sweep`` runs; ``learning.run`` makes it from the command line's options."""

    domains: tuple[str, ...] = TEST_DOMAINS
    """Test domains, and ``ipc/<folder>`` for folders of ``ipc``."""
    ipc: Path | None = None
    walks: tuple[int, ...] = WALKS
    seeds: tuple[int, ...] = (0, 1, 2)
    learners: tuple[str, ...] = OURS
    planner: str = "fast-downward"
    timeout: float = 60.0
    out: Path = Path("out/bench")
    workers: int = WORKERS
    """Processes drawing the walks (``collect``)."""
    noise: Noise | None = None
    """Noise on the training data (``with_noise``), or clean data."""


@dataclass(frozen=True)
class Noise:
    """Rates of ``with_noise``: atoms flipped per observation, successes recorded failed."""

    atoms: float = 0.0
    failures: float = 0.0

    def __str__(self) -> str:
        return f"atoms={self.atoms:g},failures={self.failures:g}"

    def apply(self, data: Sequence[Dataset], seed: int) -> list[Dataset]:
        """``data`` (one dataset per training problem) corrupted, problem i seeded as its
        walks are."""
        from ltl2pddl.data.noise import with_noise

        return [with_noise(d, atoms=self.atoms, failures=self.failures,
                           seed=walk_seed(seed, i)) for i, d in enumerate(data)]


@dataclass(frozen=True)
class Case:
    """One domain under one seed: the true domain's file and the problems to plan on, the
    first ``TRAINING_PROBLEMS`` of them walked for data."""

    domain: str
    domain_path: Path
    problems: tuple[TrueProblem, ...]

    @property
    def training(self) -> tuple[TrueProblem, ...]:
        return self.problems[:TRAINING_PROBLEMS]


def suite_case(domain: str, seed: int) -> Case:
    """A test domain's suite for ``seed``, read with the true domain."""
    from ltl2pddl.app.bench.pddl_goals import load_test_problems
    from ltl2pddl.io.pddl_reader import read_pddl_text

    if domain not in TEST_DOMAINS:
        raise UnknownName(f"{domain}: not one of the tests' domains ({', '.join(TEST_DOMAINS)})")
    problems, _ = load_test_problems()
    path = problems.domain_file(domain)
    text = path.read_text(encoding="utf-8")
    made = problems.suite(domain, seed)[:PROBLEMS]
    return Case(domain, path, tuple(
        TrueProblem(m.name, m.text, read_pddl_text(text, m.text, m.name)) for m in made))


def ipc_case(folder: Path) -> Case:
    """An IPC domain folder's first ``PROBLEMS`` problem files (by name)."""
    from ltl2pddl.io.pddl_reader import read_pddl_problem

    domain = folder / "domain.pddl"
    files = sorted(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")[:PROBLEMS]
    if not files:
        raise InputError(f"{folder} has a domain.pddl but no problem files")
    return Case(f"ipc/{folder.name}", domain,
                tuple(TrueProblem(p.stem, p.read_text(encoding="utf-8"),
                                  read_pddl_problem(domain, p)) for p in files))


def walk_seed(seed: int, problem: int) -> int:
    """The walks' seed on training problem ``problem`` under sweep seed ``seed``."""
    return 1000 * seed + problem


def prefix(data: Dataset, walks: int) -> Dataset:
    """The first ``walks`` walks of ``data``: what ``random_walk_dataset`` gives for
    ``walks`` with the same seed (see the module doc)."""
    return Dataset(data.universe, data.trajectories[:walks],
                   {**data.metadata, "trajectories": walks})


def training_data(case: Case, seed: int, walks: int) -> list[Dataset]:
    """``walks`` walks of ``STEPS`` on each training problem."""
    return collect(_training_jobs(case, seed, walks), workers=1)


def held_out_data(case: Case, seed: int) -> list[Dataset]:
    """``HELD_OUT_WALKS`` walks on each training problem, from the held-out seeds."""
    return collect(_held_out_jobs(case, seed), workers=1)


WalkJob = tuple["Problem", int, int]
"""(problem, walks, seed) of one ``random_walk_dataset``."""


def _training_jobs(case: Case, seed: int, walks: int) -> list[WalkJob]:
    return [(p.problem, walks, walk_seed(seed, i)) for i, p in enumerate(case.training)]


def _held_out_jobs(case: Case, seed: int) -> list[WalkJob]:
    from ltl2pddl.data.collect import held_out_seed

    return [(p.problem, HELD_OUT_WALKS, held_out_seed(walk_seed(seed, i)))
            for i, p in enumerate(case.training)]


_JOBS: list[WalkJob] = []
"""The jobs of the ``collect`` running now, which its forked workers inherit (a UP problem
need not pickle: only the index goes to a worker, only the dataset comes back)."""


def _walk(index: int) -> Dataset:
    from skills.pddl.world import random_walk_dataset

    problem, walks, seed = _JOBS[index]
    return random_walk_dataset(problem, walks, STEPS, seed=seed)


def collect(jobs: Sequence[WalkJob], workers: int = WORKERS) -> list[Dataset]:
    """The datasets of ``jobs``, in order; with ``workers`` > 1, in that many forked
    processes. The walks, UP's simulator at a few milliseconds a step, are most of the
    sweep's time (a minute for 3 x 100 walks of blocks), and each job is independent. A
    fork, as ``engines.forked`` does for every planner call: the children only run UP."""
    global _JOBS
    if workers <= 1 or len(jobs) <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        _JOBS = list(jobs)
        try:
            return [_walk(i) for i in range(len(jobs))]
        finally:
            _JOBS = []
    _JOBS = list(jobs)
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)),
                                 mp_context=multiprocessing.get_context("fork")) as pool:
            return list(pool.map(_walk, range(len(jobs))))
    finally:
        _JOBS = []


# ------------------------------------------------------------------------------ learning


class LearnerFailed(Ltl2pddlError):
    """A learner gave no domain; the reason is the row's ``failed: ...``."""


def learn(learner: str, datasets: Sequence[Dataset], case: Case, seed: int,
          peers_root: Path = Path("out/bench")) -> LearnedDomain:
    """The domain ``learner`` learns from ``datasets``, as PDDL text; a peer's venv is
    built (once) under ``peers_root``, the bench's output folder."""
    if learner in OURS:
        from learners import learn_model

        try:
            if learner == "intersect":
                model = learn_model(list(datasets), method="intersect", seed=seed,
                                    progress=False)
            else:
                model = learn_model(list(datasets), method="lnn", seed=seed, progress=False,
                                    safe=learner == "lnn")
        except InputError as refused:  # noisy data it cannot read: the row says why
            raise LearnerFailed(str(refused)) from refused
        return exported_domain(model, case.problems[0].problem)
    if learner in PEERS:
        return LearnedDomain(_peer_domain(learner, datasets, case, peers_root))
    raise UnknownName(f"unknown learner {learner!r}; choose from {', '.join(LEARNERS)}")


_PEER_VENVS: dict[Path, str] = {}
"""Root -> "" once the peers' venv under it is ready in this process, else why not."""


def _peers_module() -> Any:
    try:  # written beside this one; by name, so that this module does not need it
        return importlib.import_module("ltl2pddl.app.bench.learning_peers")
    except ImportError as error:
        raise LearnerFailed(f"the peers' module is not available ({error})") from None


def ready_peers(root: Path) -> str:
    """Build (once per process) the peers' venv under ``root``; "" when ready, else why
    not. Called before a peer's learning is timed: the first build takes minutes."""
    if root not in _PEER_VENVS:
        try:
            module = _peers_module()
        except LearnerFailed as failed:
            _PEER_VENVS[root] = str(failed)
            return _PEER_VENVS[root]
        try:
            module.ensure_peer_venv(root)
            _PEER_VENVS[root] = ""
        except module.PeerFailed as failed:
            _PEER_VENVS[root] = f"no venv for the peers: {failed}"
    return _PEER_VENVS[root]


def _peer_domain(peer: str, datasets: Sequence[Dataset], case: Case, root: Path) -> str:
    learning_peers = _peers_module()
    if ready_peers(root):
        raise LearnerFailed(_PEER_VENVS[root])
    with tempfile.TemporaryDirectory(prefix=f"ltl2pddl-{peer}-") as work:
        try:
            text: str = learning_peers.learn_domain(peer, list(datasets), case.domain_path,
                                                     Path(work))
        except learning_peers.PeerFailed as failed:
            raise LearnerFailed(str(failed) or type(failed).__name__) from None
    return text


# ------------------------------------------------------------------------------ evaluation


@dataclass(frozen=True)
class Evaluation:
    """What the evaluator says of one learned text on one case."""

    outcomes: tuple[PlanOutcome, ...]
    accuracy: float | None
    held_out: int
    actions: int | None
    literals: int | None
    note: str = ""
    """Why the accuracy (or the size) is missing: the learned domain did not read."""


def evaluate(learned: LearnedDomain, case: Case, held_out: Sequence[Dataset],
             planner: str = "fast-downward", timeout: float = 60.0) -> Evaluation:
    """Plans on every problem of ``case``, accuracy on ``held_out`` (one per training
    problem), the size; a problem the learned domain does not read with is ``unreadable``."""
    paired: list[Problem | Unreadable] = []
    for true in case.problems:
        try:
            paired.append(pair(learned, true))
        except Unreadable as error:
            paired.append(error)
    outcomes = tuple(
        PlanOutcome(true.name, "unreadable", failure=str(p)) if isinstance(p, Unreadable)
        else _planned(learned, p, true, planner, timeout)
        for p, true in zip(paired, case.problems, strict=True))
    training = [p for p in paired[: len(case.training)] if not isinstance(p, Unreadable)]
    if len(training) < len(case.training):
        reason = next(p for p in paired if isinstance(p, Unreadable))
        return Evaluation(outcomes, None, 0, None, None, f"unreadable: {reason}")
    accuracy, count, _ = successor_accuracy(learned, training,
                                            [d.transitions for d in held_out],
                                            case.problems[0].problem)
    actions, literals = domain_size(training[0])
    return Evaluation(outcomes, accuracy, count, actions, literals)


def _planned(learned: LearnedDomain, paired: Problem, true: TrueProblem, planner: str,
             timeout: float) -> PlanOutcome:
    """The plan on ``true`` with the domain ``for_problem`` gives; accuracy and size are
    the whole domain's, as written."""
    planned = for_problem(learned, true)
    if planned is not learned:
        try:
            paired = pair(planned, true)
        except Unreadable as error:
            return PlanOutcome(true.name, "unreadable", failure=str(error))
    return plan_outcome(planned, paired, true, planner, timeout)


@dataclass(frozen=True)
class Row:
    """One (domain, K, seed, learner): the CSV's row."""

    domain: str
    walks: int
    seed: int
    learner: str
    problems: int
    found: int | None
    valid: int | None
    accuracy: float | None
    held_out: int
    transitions: int
    learn_seconds: float | None
    actions: int | None
    literals: int | None
    status: str = "ok"
    """``ok``, ``failed: <reason>`` (no domain learned) or ``unreadable: <reason>``."""
    unsafe: tuple[str, ...] = ()
    """``<problem>: <first failing step>`` of each invalid plan."""
    outcomes: tuple[PlanOutcome, ...] = field(default=(), compare=False, repr=False)

    @property
    def safe(self) -> bool:
        """A domain learned and read, and no plan found on it invalid."""
        return self.status == "ok" and self.found is not None and self.valid == self.found

    def line(self) -> str:
        """The row as printed while the sweep runs."""
        head = f"{self.domain} K={self.walks} seed {self.seed} {self.learner}:"
        if self.found is None:
            return f"{head} {self.status}"
        accuracy = "–" if self.accuracy is None else f"{100 * self.accuracy:.1f}%"
        text = (f"{head} {self.valid}/{self.found} plans valid of {self.problems}, "
                f"accuracy {accuracy}, {self.literals} literals, "
                f"learned in {self.learn_seconds:.1f} s")
        if self.status != "ok":
            text += f" ({self.status})"
        return text + "".join(f"\n    unsafe: {u}" for u in self.unsafe)


def make_row(case: Case, walks: int, seed: int, learner: str, transitions: int,
             seconds: float, evaluation: Evaluation) -> Row:
    found = sum(o.found for o in evaluation.outcomes)
    valid = sum(o.status == "valid" for o in evaluation.outcomes)
    unsafe = tuple(f"{o.problem}: {o.failure}" for o in evaluation.outcomes
                   if o.status == "invalid")
    return Row(case.domain, walks, seed, learner, len(evaluation.outcomes), found, valid,
               evaluation.accuracy, evaluation.held_out, transitions, seconds,
               evaluation.actions, evaluation.literals, evaluation.note or "ok", unsafe,
               evaluation.outcomes)


def failed_row(case: Case, walks: int, seed: int, learner: str, transitions: int,
               reason: str) -> Row:
    return Row(case.domain, walks, seed, learner, len(case.problems), None, None, None, 0,
               transitions, None, None, None, f"failed: {reason}")


# ------------------------------------------------------------------------------ the sweep


def sweep_case(case: Case, seed: int, options: SweepOptions,
               note: Callable[[str], None] = print) -> list[Row]:
    """Every K and learner of ``options`` on one domain and seed, a line per row to
    ``note`` as it finishes."""
    started = time.perf_counter()
    training = _training_jobs(case, seed, max(options.walks))
    collected = collect(training + _held_out_jobs(case, seed), options.workers)
    full, held = collected[: len(training)], collected[len(training):]
    note(f"{case.domain} seed {seed}: {max(options.walks)} walks on each of "
         f"{len(case.training)} problems, {HELD_OUT_WALKS} held out "
         f"({time.perf_counter() - started:.0f} s)")
    evaluated: dict[tuple[str, tuple[tuple[str, str], ...]], Evaluation] = {}
    rows = []
    for walks in sorted(options.walks):
        data = [prefix(d, walks) for d in full]
        if options.noise is not None:
            data = options.noise.apply(data, seed)
        transitions = sum(len(d) for d in data)
        for learner in options.learners:
            if learner in PEERS:
                ready_peers(options.out)  # not timed: the first build takes minutes
            begun = time.perf_counter()
            try:
                learned = learn(learner, data, case, seed, options.out)
            except LearnerFailed as failed:
                row = failed_row(case, walks, seed, learner, transitions, str(failed))
            else:
                seconds = time.perf_counter() - begun
                key = (learned.text, tuple(sorted(learned.actions.items())))
                if key not in evaluated:
                    evaluated[key] = evaluate(learned, case, held, options.planner,
                                              options.timeout)
                row = make_row(case, walks, seed, learner, transitions, seconds,
                               evaluated[key])
            note(row.line())
            rows.append(row)
    return rows


def run_sweep(options: SweepOptions, note: Callable[[str], None] = print) -> list[Row]:
    """The whole sweep, domain by domain; the CSV and the table are (re)written after each
    domain, so that a long run stopped early keeps what it measured. The caller refuses
    existing outputs beforehand (``learning.run``)."""
    rows: list[Row] = []
    started = time.perf_counter()
    for domain in options.domains:
        begun = time.perf_counter()
        for seed in options.seeds:
            if domain.startswith("ipc/"):
                assert options.ipc is not None
                case = ipc_case(options.ipc / domain.removeprefix("ipc/"))
            else:
                case = suite_case(domain, seed)
            rows += sweep_case(case, seed, options, note)
        write(rows, options)
        note(f"{domain}: {time.perf_counter() - begun:.0f} s")
    note(f"sweep: {len(rows)} rows in {time.perf_counter() - started:.0f} s")
    return rows


def write(rows: Sequence[Row], options: SweepOptions) -> tuple[Path, Path]:
    md, table = options.out / f"{OUTPUT}.md", options.out / f"{OUTPUT}.csv"
    atomic_write_text(table, rows_csv(rows), overwrite=True)
    atomic_write_text(md, markdown(rows, options), overwrite=True)
    return md, table


# ------------------------------------------------------------------------------ tables


def _cell(value: float | int | None, digits: int = 3) -> str:
    if value is None:
        return ""
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def rows_csv(rows: Iterable[Row]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_FIELDS)
    for r in rows:
        writer.writerow([r.domain, r.walks, r.seed, r.learner, r.problems, _cell(r.found),
                         _cell(r.valid), _cell(r.accuracy, 4), r.held_out, r.transitions,
                         _cell(r.learn_seconds, 2), _cell(r.actions), _cell(r.literals),
                         r.status, "; ".join(r.unsafe)])
    return buffer.getvalue()


HEADER = ("| domain | K | learner | plans valid/found of total | held-out accuracy | "
          "literals | learn (s) |\n|---|---|---|---|---|---|---|")


def _groups(rows: Iterable[Row]) -> dict[tuple[str, int, str], list[Row]]:
    groups: dict[tuple[str, int, str], list[Row]] = {}
    for r in rows:
        groups.setdefault((r.domain, r.walks, r.learner), []).append(r)
    return groups


def _mean(values: Sequence[float]) -> float | None:
    return statistics.fmean(values) if values else None


def table_line(group: Sequence[Row]) -> str:
    """One (domain, K, learner) over its seeds."""
    first = group[0]
    done = [r for r in group if r.found is not None]
    failed = [r for r in group if r.found is None]
    if not done:
        plans = first.status if len({r.status for r in group}) == 1 else \
            f"failed on {len(failed)} of {len(group)} seeds: {failed[0].status}"
    else:
        valid = sum(r.valid or 0 for r in done)
        found = sum(r.found or 0 for r in done)
        total = sum(r.problems for r in done)
        plans = f"{valid}/{found} of {total}"
        if valid < found:
            plans = f"**{plans}** ({found - valid} invalid)"
        if failed:
            plans += f"; failed on {len(failed)} of {len(group)} seeds: {failed[0].status}"
        odd = [r for r in done if r.status != "ok"]
        if odd:
            plans += f"; on {len(odd)} of {len(group)} seeds {odd[0].status}"
    accuracy = _mean([r.accuracy for r in done if r.accuracy is not None])
    literals = _mean([float(r.literals) for r in done if r.literals is not None])
    seconds = _mean([r.learn_seconds for r in done if r.learn_seconds is not None])
    return (f"| {first.domain} | {first.walks} | {first.learner} | {plans} | "
            f"{'–' if accuracy is None else f'{100 * accuracy:.1f}%'} | "
            f"{'–' if literals is None else f'{literals:g}'} | "
            f"{'–' if seconds is None else f'{seconds:.1f}'} |")


def by_k(rows: Sequence[Row]) -> list[str]:
    """Plans valid/found of total over the seeds, a row per (domain, learner) and a column
    per K: the README's table, where the price of each learner reads across."""
    groups = _groups(rows)
    ks = sorted({r.walks for r in rows})
    lines = ["| domain | learner | " + " | ".join(f"K={k}" for k in ks) + " |",
             "|---|---|" + "---|" * len(ks)]
    for domain, learner in dict.fromkeys((r.domain, r.learner) for r in rows):
        cells = []
        for k in ks:
            done = [r for r in groups.get((domain, k, learner), []) if r.found is not None]
            valid = sum(r.valid or 0 for r in done)
            found = sum(r.found or 0 for r in done)
            text = f"{valid}/{found} of {sum(r.problems for r in done)}" if done else "–"
            cells.append(f"**{text}**" if valid < found else text)
        lines.append(f"| {domain} | {learner} | " + " | ".join(cells) + " |")
    return lines


def readings(rows: Sequence[Row]) -> list[str]:
    """Per domain: the first K from which each learner is safe on every seed, and every
    unsafe plan named."""
    out = []
    groups = _groups(rows)
    for domain in dict.fromkeys(r.domain for r in rows):
        parts = []
        learners = dict.fromkeys(r.learner for r in rows if r.domain == domain)
        for learner in learners:
            ks = sorted({k for d, k, lr in groups if d == domain and lr == learner})
            safe = [k for k in ks if all(r.safe for r in groups[(domain, k, learner)])]
            if not safe:
                parts.append(f"{learner} never")
                continue
            later = [k for k in ks if k > safe[0] and k not in safe]
            again = f" (unsafe again at K={', '.join(map(str, later))})" if later else ""
            parts.append(f"{learner} from K={safe[0]}{again}")
        line = f"- **{domain}**: safe on every seed: {'; '.join(parts)}."
        unsafe: dict[str, list[str]] = {}
        for r in rows:
            if r.domain == domain:
                unsafe.setdefault(r.learner, []).extend(
                    f"K={r.walks} seed {r.seed} {u}" for u in r.unsafe)
        plans = {learner: named for learner, named in unsafe.items() if named}
        if not plans:
            line += " No unsafe plan."
        for learner, named in plans.items():
            more = len(named) - SHOWN_UNSAFE
            line += (f"\n  - {learner}, {len(named)} unsafe plan{'s' if len(named) > 1 else ''}: "
                     + "; ".join(named[:SHOWN_UNSAFE])
                     + (f"; and {more} more (learning-pddl.csv)" if more > 0 else ""))
        out.append(line)
    return out


def markdown(rows: Sequence[Row], options: SweepOptions) -> str:
    seeds = ", ".join(map(str, options.seeds))
    lines = [
        "# Learning on PDDL domains: the price of learning",
        "",
        f"Seeds {seeds}; K random walks of {STEPS} steps on each of the first "
        f"{TRAINING_PROBLEMS} problems; plans on {PROBLEMS} problems per seed "
        f"({options.planner}, {options.timeout:g} s), validated on the true domain; "
        f"held-out accuracy on {HELD_OUT_WALKS} walks per training problem. "
        + (f"Training data noisy ({options.noise}; held-out walks clean). "
           if options.noise is not None else "")
        + "Aggregated over the seeds; every row in learning-pddl.csv.",
        "",
        "Plans valid/found of total, by K (bold: some plan invalid):",
        "",
        *by_k(rows),
        "",
        HEADER,
        *(table_line(group) for group in _groups(rows).values()),
        "",
        "Reading (safe: no invalid plan on any seed):",
        "",
        *readings(rows),
    ]
    return "\n".join(lines) + "\n"
