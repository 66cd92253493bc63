"""Skill benchmark for the Reacher: the learned reaching policy against the IK + PD fallback.

Single reaches go from random start poses to random balls (no precedences, so every
reach should register); chains of five visit every ball in a random order that respects
the paper's precedences. Both controllers run the same trials (same seeds: the same
starts, balls and orders). The learned policy is judged against the issue's marks (97%
of reaches, 95% of chains); the fallback is shown beside it, not judged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ltl2pddl.app.bench.common import JobOptions
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

if TYPE_CHECKING:
    from skills.reacher.evaluation import SkillsBenchmark

OUTPUT = "reacher_skills.md"


@dataclass(frozen=True)
class ReacherSkillsOptions(JobOptions):
    """One job per controller."""

    trials: int = 200
    """Single reaches per controller."""
    chains: int = 50
    """Chains of five visits per controller."""
    layouts: int = 10
    """Ball layouts (seeds 0..layouts-1) the trials are spread over."""
    policy: str | None = None
    """The learned policy's ``.json`` (``None``: the shipped one)."""


QUICK = ReacherSkillsOptions(trials=20, chains=5, layouts=2)


def table(bench: SkillsBenchmark) -> str:
    """One row per controller: reaches, chains, control steps and wall time."""
    from skills.reacher.evaluation import CONTROLLER_TITLES

    lines = ["| controller | single reaches | control steps per reach (max) | chains of five | "
             "visits in chains | control steps per chain (max) | unsettled | ms wall per "
             "reach |", "|---|---|---|---|---|---|---|---|"]
    for name, r, c in bench.reports:
        lines.append(
            f"| {CONTROLLER_TITLES.get(name, name)} | {r.successes}/{r.trials} "
            f"({100 * r.rate:.1f}%) | {r.mean_steps:.1f} ({r.max_steps}) | {c.successes}/"
            f"{c.trials} ({100 * c.rate:.1f}%) | {c.visit_successes}/{c.visits} | "
            f"{c.mean_steps:.1f} ({c.max_steps}) | {r.unsettled + c.unsettled} | "
            f"{1000 * r.wall_seconds:.1f} |")
    return "\n".join(lines)


def run(options: ReacherSkillsOptions = ReacherSkillsOptions()) -> int:
    """Run the trials, print and write ``out/reacher_skills.md``; exit 1 unless the learned
    policy meets the marks."""
    from skills.reacher.evaluation import CHAIN_MARK, REACH_MARK

    if options.trials < 1 or options.chains < 1 or options.layouts < 1:
        raise InputError("--trials, --chains and --layouts must be at least 1")
    target = options.out / OUTPUT
    if target.exists() and not options.force:
        raise RefusingToOverwrite(f"{target} already exists; pass --force to replace it")
    print(f"{options.trials} single reaches and {options.chains} chains of five per "
          f"controller over {options.layouts} ball layouts (seed {options.seed})", flush=True)
    from ltl2pddl.backends import JobsFailed, backend

    jobs = [(name, options) for name in CONTROLLERS]
    reports: dict[int, Any] = {}
    failed = []
    for outcome in backend(options.backend, options.workers).run(_trials, jobs):
        if outcome.value is None:
            failed.append((jobs[outcome.index][0], outcome))
        else:
            reports[outcome.index] = outcome.value
    if failed:
        raise JobsFailed(failed, len(jobs))
    from skills.reacher.evaluation import SkillsBenchmark

    bench = SkillsBenchmark(tuple(reports[i] for i in range(len(jobs))))
    print(bench.format())
    text = table(bench)
    print("\n" + text)
    atomic_write_text(target, text + "\n", overwrite=options.force)
    print(f"\nwrote {target}")
    if not bench.passed:
        print(f"the learned policy is below the marks ({100 * REACH_MARK:.0f}% of reaches, "
              f"{100 * CHAIN_MARK:.0f}% of chains)")
        return 1
    return 0


CONTROLLERS = ("learned", "ik")


def _trials(state: object, job: tuple[str, ReacherSkillsOptions]) -> Any:
    """One controller's reaches and chains (``compare_controllers``' loop body, on the
    same seeds): a backend's job."""
    from skills.reacher.evaluation import chain_trials, make_controller, reach_trials

    name, options = job
    controller = make_controller(name, options.policy if name == "learned" else None)
    return (name, reach_trials(options.trials, options.seed, options.layouts, controller),
            chain_trials(options.chains, options.seed, options.layouts, controller))
