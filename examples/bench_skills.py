"""Benchmark: how often each blocks skill achieves its operator, learned policy vs IK.

    python examples/bench_skills.py [--trials 100] [--seed 0] [--policy PATH]

Each trial starts from a fresh random configuration (towers included) in which the
operator's precondition holds (see ``skills.blocks.evaluation``) and counts as a success
only when the labels read from the simulator afterwards are exactly the operator's
effect. Both controllers run the same trials (same seeds). Writes out/bench/skills.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ltl2pddl.io.files import atomic_write_text
from skills.blocks.evaluation import OPERATORS, SkillReport, skill_trials
from skills.blocks.pybullet_world import BulletBlocksWorld


def table(reports: dict[str, dict[str, SkillReport]]) -> str:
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--blocks", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--policy", default=None, help="reaching policy (default: shipped)")
    parser.add_argument("--out", default="out/bench/skills.md")
    args = parser.parse_args()
    reports: dict[str, dict[str, SkillReport]] = {}
    for controller in ("learned", "ik"):
        world = BulletBlocksWorld(args.blocks, controller=controller, policy_path=args.policy)
        reports[controller] = {}
        for op in OPERATORS:
            report = skill_trials(world, op, args.trials, seed=args.seed, progress=True)
            reports[controller][op] = report
            print(f"{controller:>8} {op:<11} {report.successes}/{report.trials} "
                  f"({report.mean_seconds:.2f} s each)", flush=True)
        world.close()
    text = table(reports)
    print("\n" + text)
    atomic_write_text(Path(args.out), text + "\n", overwrite=True)
    print(f"\nwrote {args.out}")
    worst = min(r.rate for r in reports["learned"].values())
    return 0 if worst >= 0.95 else 1


if __name__ == "__main__":
    raise SystemExit(main())
