"""Skill benchmark for Room: the learned ``FromTo`` controller against shortest paths.

Trials are random layouts (grids of 3x3 to 10x10 rooms of every supported room size, and
the named layouts), rooms, start cells, held keys and opened locks, and a direction (see
``skills.room.evaluation``). Passable trials must enter the target room with the room's
keys collected, and are compared in steps with the shortest-path controller from the same
state; blocked ones (a wall, a lock without its key) must fail and restore the env. Both
controllers run the same trials (same seed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ltl2pddl.app.bench.common import JobOptions
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

if TYPE_CHECKING:
    from skills.room.evaluation import ControllerEvaluation

OUTPUT = "room_skills.md"
KEYS = "learned, a key lying in the room"


@dataclass(frozen=True)
class RoomSkillsOptions(JobOptions):
    """One job per controller, and one for the key trials."""

    trials: int = 1000
    """Passable trials per controller."""
    blocked: int = 1000
    """Blocked trials per controller."""
    key_trials: int = 200
    """Passable trials of the learned controller from states with a key lying in the room
    (rare among random states, so measured apart)."""
    layouts: int = 50
    """Random layouts the trials draw from (besides the named ones)."""
    policy: str | None = None
    """The learned controller's policy (``.json`` beside its ``.pt`` weights; ``None``:
    the shipped one)."""


QUICK = RoomSkillsOptions(trials=100, blocked=100, key_trials=20, layouts=5)


def table(reports: dict[str, ControllerEvaluation]) -> str:
    """One row per controller, then the learned controller's figures per room size."""
    lines = ["| controller | passable trials entered | with a key to collect | mean steps "
             "(shortest path) | step ratio | blocked: false successes | not restored | s |",
             "|---|---|---|---|---|---|---|---|"]
    for name, r in reports.items():
        blocked = f"{r.false_successes}/{r.blocked_trials}" if r.blocked_trials else "–"
        lines.append(
            f"| {name} | {r.successes}/{r.trials} ({100 * r.success_rate:.1f}%) | "
            f"{r.key_successes}/{r.key_trials} | {r.mean_steps:.2f} ({r.mean_shortest:.2f}) | "
            f"{r.step_ratio:.3f} | {blocked} | {r.unrestored} | {r.seconds:.0f} |")
    learned = reports["learned"]
    lines += ["", "| room size | passable trials entered | step ratio |", "|---|---|---|"]
    for size in learned.by_size:
        ratio = size.steps / size.shortest if size.shortest else float("nan")
        lines.append(f"| {size.room_size}x{size.room_size} | {size.successes}/{size.trials} | "
                     f"{ratio:.3f} |")
    return "\n".join(lines)


def run(options: RoomSkillsOptions = RoomSkillsOptions()) -> int:
    """Run the trials, print and write ``out/room_skills.md``; exit 1 unless the learned
    controller meets the acceptance figures (``ControllerEvaluation.acceptable``)."""
    from skills.room.evaluation import SUCCESS_TARGET
    from skills.room.learned import LearnedRoomController

    if options.trials < 1 or options.blocked < 0 or options.layouts < 0:
        raise InputError("--trials must be at least 1, --blocked and --layouts at least 0")
    target = options.out / OUTPUT
    if target.exists() and not options.force:
        raise RefusingToOverwrite(f"{target} already exists; pass --force to replace it")
    LearnedRoomController.load(options.policy)  # a bad policy file stops us before any work
    from ltl2pddl.backends import JobsFailed, backend

    jobs = [("learned", options), ("bfs", options)]
    if options.key_trials:
        jobs.append((KEYS, options))
    found: dict[str, ControllerEvaluation] = {}
    failed = []
    for outcome in backend(options.backend, options.workers).run(_evaluate, jobs):
        name = jobs[outcome.index][0]
        if outcome.value is None:
            failed.append((name, outcome))
            continue
        report = found[name] = outcome.value
        lines = report.summary().splitlines()
        shown = lines[:2] if name == KEYS else lines
        print(f"{name}:\n  " + "\n  ".join(shown), flush=True)
    if failed:
        raise JobsFailed(failed, len(jobs))
    reports = {name: found[name] for name, _ in jobs}
    text = table(reports)
    print("\n" + text)
    atomic_write_text(target, text + "\n", overwrite=options.force)
    print(f"\nwrote {target}")
    keys_ok = KEYS not in reports or reports[KEYS].success_rate >= SUCCESS_TARGET
    return 0 if reports["learned"].acceptable() and keys_ok else 1


def _evaluate(state: object, job: tuple[str, RoomSkillsOptions]) -> ControllerEvaluation:
    """One controller's trials (or the learned one's key trials): a backend's job."""
    from skills.room.controllers import run_from_to
    from skills.room.evaluation import evaluate_controller
    from skills.room.learned import LearnedRoomController

    name, options = job
    progress = options.progress and options.workers == 1
    controller = run_from_to if name == "bfs" else LearnedRoomController.load(options.policy)
    if name == KEYS:
        return evaluate_controller(controller, options.key_trials, 0, seed=options.seed,
                                   layouts=options.layouts, progress=progress,
                                   with_keys=True)
    return evaluate_controller(controller, options.trials, options.blocked, seed=options.seed,
                               layouts=options.layouts, progress=progress)
