"""Skill benchmark: how often each blocks skill achieves its operator, learned policy vs IK.

Each trial starts from a fresh random configuration (towers included) in which the
operator's precondition holds (see ``skills.blocks.evaluation``) and counts as a success
only when the labels read from the simulator afterwards are exactly the operator's
effect. Both controllers run the same trials (same seeds).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ltl2pddl.app.bench.common import JobOptions
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

if TYPE_CHECKING:
    from skills.blocks.evaluation import SkillReport

OUTPUT = "skills.md"
CONTROLLERS = ("learned", "ik")
WORST_RATE = 0.95
"""The learned skills must succeed this often for the benchmark to pass (exit 0)."""


@dataclass(frozen=True)
class SkillsOptions(JobOptions):
    """One job per controller and operator, on a worker that keeps its simulators warm."""

    trials: int = 100
    """Trials per operator and controller."""
    blocks: int = 4
    policy: str | None = None
    """Reaching policy (``.json`` description beside its ``.pt`` weights) of the learned
    controller (``None``: the shipped one)."""


QUICK = SkillsOptions(trials=5)


def table(reports: Mapping[str, Mapping[str, SkillReport]]) -> str:
    """The README's table: one row per operator, both controllers side by side."""
    from skills.blocks.evaluation import OPERATORS

    lines = ["| operator | learned (SAC+HER) | IK fallback | learned: sim steps, s | "
             "IK: sim steps, s |", "|---|---|---|---|---|"]
    for op in OPERATORS:
        learned, ik = reports["learned"][op], reports["ik"][op]
        lines.append(
            f"| {op} | {learned.successes}/{learned.trials} ({100 * learned.rate:.0f}%) | "
            f"{ik.successes}/{ik.trials} ({100 * ik.rate:.0f}%) | "
            f"{learned.mean_sim_steps:.0f}, {learned.mean_seconds:.2f} | "
            f"{ik.mean_sim_steps:.0f}, {ik.mean_seconds:.2f} |")
    return "\n".join(lines)


def run(options: SkillsOptions = SkillsOptions()) -> int:
    """Run the trials, print and write ``out/skills.md``; exit 1 if a learned skill
    succeeds less than 95% of the time."""
    from skills.blocks.evaluation import OPERATORS

    if options.trials < 1:
        raise InputError(f"--trials must be at least 1, got {options.trials}")
    target = options.out / OUTPUT
    if target.exists() and not options.force:
        raise RefusingToOverwrite(f"{target} already exists; pass --force to replace it")
    from ltl2pddl.backends import JobsFailed, backend

    jobs = [(controller, op, options) for controller in CONTROLLERS for op in OPERATORS]
    reports: dict[str, dict[str, SkillReport]] = {c: {} for c in CONTROLLERS}
    failed = []
    for outcome in backend(options.backend, options.workers).run(_trials, jobs,
                                                                  setup=_Worlds):
        controller, op, _ = jobs[outcome.index]
        if outcome.value is None:
            failed.append((f"{controller} {op}", outcome))
            continue
        report = reports[controller][op] = outcome.value
        print(f"{controller:>8} {op:<11} {report.successes}/{report.trials} "
              f"({report.mean_seconds:.2f} s each)", flush=True)
    if failed:
        raise JobsFailed(failed, len(jobs))
    reports = {c: {op: reports[c][op] for op in OPERATORS} for c in CONTROLLERS}
    text = table(reports)
    print("\n" + text)
    atomic_write_text(target, text + "\n", overwrite=options.force)
    print(f"\nwrote {target}")
    worst = min(r.rate for r in reports["learned"].values())
    return 0 if worst >= WORST_RATE else 1


class _Worlds:
    """A worker's simulators, one per controller, built when first needed and kept: each
    trial resets its world from its own seed, so which worker ran what before does not
    change a report."""

    def __init__(self) -> None:
        self.worlds: dict[tuple[str, int, str | None], Any] = {}

    def get(self, controller: str, options: SkillsOptions) -> Any:
        from skills.blocks.pybullet_world import BulletBlocksWorld

        key = (controller, options.blocks, options.policy)
        if key not in self.worlds:
            self.worlds[key] = BulletBlocksWorld(options.blocks, controller=controller,
                                                 policy_path=options.policy)
        return self.worlds[key]

    def close(self) -> None:
        for world in self.worlds.values():
            world.close()


def _trials(worlds: _Worlds, job: tuple[str, str, SkillsOptions]) -> SkillReport:
    """One operator's trials with one controller: a backend's job."""
    from skills.blocks.evaluation import skill_trials

    controller, op, options = job
    return skill_trials(worlds.get(controller, options), op, options.trials,
                        seed=options.seed, progress=options.progress and options.workers == 1)
