"""The experiment sweep: domain × family × task × method × seed, as resumable jobs.

``ltl2pddl experiments`` builds the job list from ``SweepOptions`` and runs it with
``ltl2pddl.app.experiments.jobs.run_sweep`` into ``out``: a CSV per finished job under
``out/jobs/``, then ``baselines.csv`` (every baseline checkpoint) and ``ours.csv``
(every data budget of our method). Run it again after an interruption and it picks up
where it stopped; the CSVs come out the same as from an uninterrupted run.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ltl2pddl.app.experiments import PART_NAMES, counterexample
from ltl2pddl.app.experiments.baselines import METHODS, BaselineJob, run_baseline
from ltl2pddl.app.experiments.domains import DOMAINS
from ltl2pddl.app.experiments.jobs import SweepResult, run_sweep, to_run
from ltl2pddl.app.experiments.ours import OursJob, run_ours
from ltl2pddl.errors import InputError
from ltl2pddl.ltl.samplers import FAMILIES


@dataclass(frozen=True)
class SweepOptions:
    domains: tuple[str, ...] = DOMAINS
    tasks: int = 20
    """Training tasks per family (and as many unseen ones)."""
    seeds: int | None = None
    """Seeds per domain (None: ``DEFAULT_SEEDS``, 5 on the twins and 3 in Room)."""
    seed: int = 0
    """The first seed; runs use ``seed .. seed + seeds - 1``."""
    methods: tuple[str, ...] = METHODS
    train_steps: int = 20_000
    new_steps: int = 10_000
    every: int | None = None
    """Baselines' operators between evaluations (None: the log-spaced grid,
    ``baselines.checkpoint_grid``)."""
    episodes: int = 5
    budgets: tuple[int, ...] = (10, 20, 50, 100, 200, 500, 1000)
    """Our method's data budgets, in operators."""
    ours_episodes: int = 2
    planner: str = "ltl2pddl-vi"
    actions: str = "all"
    """The baselines' operators: every grounding (``all``, as the paper) or those the
    skills offer where the agent stands (``local``)."""
    counterexample_steps: tuple[int, ...] = (1000, 2000, 5000, 10_000, 20_000)
    """Training operators of each baseline on the counter-example, one job per budget
    (empty: skip it)."""
    sensitivity_tasks: int = 5
    """The sensitivity part: the baselines at the reference implementation's settings on
    the first this many tasks of each family, the first seed (0: skip it)."""
    physical_tasks: int = 3
    """The PyBullet subset: the first this many tasks of each family's lists, one seed
    (0: no subset)."""
    physical_train_steps: int = 2000
    physical_new_steps: int = 1000
    physical_episodes: int = 3
    parts: tuple[str, ...] = PART_NAMES
    """Which parts to run."""
    workers: int = 2
    """Local worker processes, or the CPUs of a local Ray (``backend="ray"`` without
    ``RAY_ADDRESS``)."""
    backend: str = "local"
    """Where the jobs run: ``local`` or ``ray`` (``ltl2pddl.backends``)."""
    out: Path = Path("out/experiments")
    progress: bool = True
    reuse_unrecorded: bool = False
    """Use job files that have no parameters file beside them (``jobs.to_run``)."""


PHYSICAL_DOMAINS = ("reacher", "blocks")
"""The domains whose curves run on a twin, so that a subset runs in PyBullet too (Room's
curves run in its real world already)."""

DEFAULT_SEEDS = {"room": 3, "reacher": 5, "blocks": 5}
"""Seeds per domain: the twins are cheap, Room's real world is not."""

QUICK = SweepOptions(domains=("reacher",), tasks=2, seeds=1, train_steps=1000, new_steps=500,
                     episodes=3, budgets=(10, 100), ours_episodes=1,
                     counterexample_steps=(), sensitivity_tasks=0, physical_tasks=0,
                     out=Path("out/experiments_quick"))
"""A check that every part runs (well under 3 minutes on 2 cores), not a measurement."""


def check(options: SweepOptions) -> None:
    unknown = [d for d in options.domains if d not in DOMAINS]
    if unknown:
        raise InputError(f"unknown experiment domain(s) {', '.join(unknown)}; use: "
                         f"{', '.join(DOMAINS)}")
    unknown_parts = [p for p in options.parts if p not in PART_NAMES]
    if unknown_parts:
        raise InputError(f"unknown part(s) {', '.join(unknown_parts)}; use: "
                         f"{', '.join(PART_NAMES)}")
    bad = [m for m in options.methods if m not in METHODS]
    if bad:
        raise InputError(f"unknown baseline(s) {', '.join(bad)}; use: {', '.join(METHODS)}")
    for name in ("tasks", "seeds", "every", "episodes", "ours_episodes", "workers",
                 "physical_episodes"):
        value = getattr(options, name)
        if value is not None and value < 1:
            raise InputError(f"--{name.replace('_', '-')} must be at least 1")
    if options.actions not in ("all", "local"):
        raise InputError(f"--baseline-actions must be all or local, got {options.actions!r}")
    if not 0 <= options.sensitivity_tasks <= options.tasks:
        raise InputError(f"--sensitivity-tasks must be between 0 and --tasks "
                         f"({options.tasks}), got {options.sensitivity_tasks}")
    if any(steps < 1 for steps in options.counterexample_steps):
        raise InputError("--counterexample-steps must be positive operator counts")
    if not 0 <= options.physical_tasks <= options.tasks:
        raise InputError(f"--physical-tasks must be between 0 and --tasks ({options.tasks}), "
                         f"got {options.physical_tasks}")
    if not options.budgets or min(options.budgets) < 1:
        raise InputError("--budgets must be positive operator counts")


def seeds_of(options: SweepOptions, domain: str) -> range:
    """The seeds a domain runs: ``--seeds`` of them if given, else its ``DEFAULT_SEEDS``."""
    count = options.seeds if options.seeds is not None else DEFAULT_SEEDS[domain]
    return range(options.seed, options.seed + count)


def baseline_jobs(options: SweepOptions) -> list[BaselineJob]:
    return [BaselineJob(domain, family, task, method, seed, options.tasks,
                        options.train_steps, options.new_steps, options.every,
                        options.episodes, actions=options.actions)
            for domain in options.domains for family in FAMILIES
            for task in range(options.tasks) for method in options.methods
            for seed in seeds_of(options, domain)]


def sensitivity_jobs(options: SweepOptions) -> list[BaselineJob]:
    """The baselines at the reference implementation's settings, on the first tasks and
    seed: the same (task, seed) runs as the main part's, so the two compare run by run."""
    return [BaselineJob(domain, family, task, method, options.seed, options.tasks,
                        options.train_steps, options.new_steps, options.every,
                        options.episodes, actions=options.actions, settings="reference")
            for domain in options.domains for family in FAMILIES
            for task in range(options.sensitivity_tasks) for method in options.methods]


def ours_jobs(options: SweepOptions) -> list[OursJob]:
    return [OursJob(domain, seed, (budget,), options.tasks, options.ours_episodes,
                    options.planner)
            for domain in options.domains
            for seed in seeds_of(options, domain)
            for budget in sorted(set(options.budgets))]


def physical_domains(options: SweepOptions) -> tuple[str, ...]:
    if not options.physical_tasks:
        return ()
    return tuple(d for d in options.domains if d in PHYSICAL_DOMAINS)


def physical_baseline_jobs(options: SweepOptions) -> list[BaselineJob]:
    """The subset in PyBullet: the twin's first tasks, its first seed, a shorter budget."""
    return [BaselineJob(domain, family, task, method, options.seed, options.tasks,
                        options.physical_train_steps, options.physical_new_steps,
                        options.every, options.physical_episodes, actions=options.actions,
                        physics=True)
            for domain in physical_domains(options) for family in FAMILIES
            for task in range(options.physical_tasks) for method in options.methods]


def physical_ours_jobs(options: SweepOptions) -> list[OursJob]:
    return [OursJob(domain, options.seed, (budget,), options.tasks, 1, options.planner,
                    physics=True, evaluated=options.physical_tasks)
            for domain in physical_domains(options) for budget in sorted(set(options.budgets))]


def counterexample_jobs(options: SweepOptions) -> list[counterexample.CounterexampleJob]:
    """Ours once per seed (its data do not depend on a budget); each baseline once per
    seed and training budget. Room's seeds."""
    if not options.counterexample_steps:
        return []
    seeds = seeds_of(options, "room")
    jobs = [counterexample.CounterexampleJob(counterexample.OURS, seed, 0) for seed in seeds]
    return jobs + [counterexample.CounterexampleJob(method, seed, steps, options.actions)
                   for steps in sorted(set(options.counterexample_steps))
                   for method in counterexample.METHODS if method != counterexample.OURS
                   for seed in seeds]


@dataclass(frozen=True)
class Part:
    """One part of the sweep: its jobs, what runs one, and the CSV that gathers them."""

    name: str
    jobs: Callable[[SweepOptions], Sequence[Any]]
    run: Callable[[Any], Sequence[Mapping[str, Any]]]
    combined: str


PARTS = (
    Part("ours", ours_jobs, run_ours, "ours.csv"),
    Part("baselines", baseline_jobs, run_baseline, "baselines.csv"),
    Part("counterexample", counterexample_jobs, counterexample.run_counterexample,
         "counterexample.csv"),
    Part("sensitivity", sensitivity_jobs, run_baseline, "sensitivity.csv"),
    Part("physical-ours", physical_ours_jobs, run_ours, "physical_ours.csv"),
    Part("physical-baselines", physical_baseline_jobs, run_baseline, "physical_baselines.csv"),
)
"""In the order they run: ours first (few jobs, and every curve is drawn against them)."""
assert tuple(part.name for part in PARTS) == PART_NAMES


@dataclass(frozen=True)
class PartResult:
    sweep: SweepResult
    seconds: float
    """Wall time of this call (jobs finished before cost nothing)."""


def run(options: SweepOptions) -> dict[str, PartResult]:
    """Every part of ``options.parts`` that has jobs, in ``PARTS`` order, on the options'
    backend. A part with failed jobs does not stop the next: the failures of all parts
    are raised together at the end (``JobsFailed``), once everything else has run."""
    from ltl2pddl.backends import JobsFailed, backend

    check(options)
    planned = [(part, part.jobs(options) if part.name in options.parts else [])
               for part in PARTS]
    for _, jobs in planned:  # every part's files, before any job runs
        to_run(options.out, jobs, options.reuse_unrecorded)
    where = backend(options.backend, options.workers)
    results = {}
    failures: list[tuple[str, Any]] = []
    total = 0
    for part, jobs in planned:
        if not jobs:
            continue
        total += len(jobs)
        started = time.perf_counter()
        try:
            result = run_sweep(jobs, part.run, options.out, combined=part.combined,
                               workers=options.workers, progress=options.progress,
                               description=part.name, backend=where,
                               reuse_unrecorded=options.reuse_unrecorded)
        except JobsFailed as exc:
            failures += exc.failures
            continue
        results[part.name] = PartResult(result, time.perf_counter() - started)
    if failures:
        raise JobsFailed(failures, total,
                         f"The other jobs are kept in {options.out / 'jobs'}; run the same "
                         "command again to retry the failed ones.")
    return results
