"""``ltl2pddl experiments``: the paper's comparison as a resumable sweep of jobs."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.options import COUNT, WORKERS, backend_argument, quiet_argument, seed_argument
from ltl2pddl.errors import InputError


def add_parser(sub: Any) -> None:
    from ltl2pddl.app.experiments import PART_NAMES
    from ltl2pddl.app.experiments.domains import DOMAINS

    exp = sub.add_parser("experiments", help="the paper's comparison: Q-learning and QRM "
                         "against learned rules + planning, as a resumable sweep of jobs",
                         description="Runs domain x family x task x method x seed as "
                         "independent jobs (a CSV each, written atomically); run it again "
                         "after an interruption and it resumes. Writes ours.csv and "
                         "baselines.csv into --out.")
    exp.add_argument("--quick", action="store_true",
                     help="a small check that every part runs (under 3 minutes)")
    exp.add_argument("--domains", nargs="+", choices=DOMAINS, default=None)
    exp.add_argument("--tasks", type=COUNT, default=None, help="per family (default 20)")
    exp.add_argument("--seeds", type=arguments.int_range(1, 1000), default=None,
                     help="seeds per domain (default 5 on the twins, 3 in Room)")
    seed_argument(exp, "the first seed")
    exp.add_argument("--train-steps", type=COUNT, default=None,
                     help="baselines' training operators per task (default 20000); also the "
                     "counter-example's budget unless --counterexample-steps is given")
    exp.add_argument("--new-steps", type=COUNT, default=None,
                     help="baselines' operators on each unseen task (default 10000)")
    exp.add_argument("--every", type=COUNT, default=None,
                     help="evaluate the baselines every N operators (default: the log-spaced "
                     "grid 25, 50, 100, 200, 300, 500, 750, 1000, then every 500 up to 5000 "
                     "and every 1000 after)")
    exp.add_argument("--baseline-actions", choices=("all", "local"), default=None,
                     help="the baselines choose among every grounding (all, the default, as "
                     "the paper) or among the operators the skills offer where the agent "
                     "stands (local: the preconditions for free)")
    exp.add_argument("--counterexample-steps", type=COUNT, nargs="+", default=None,
                     help="the baselines' training budgets on the counter-example (default "
                     "1000 2000 5000 10000 20000)")
    exp.add_argument("--sensitivity-tasks", type=arguments.int_range(0, 1000), default=None,
                     help="the sensitivity part: the baselines at the reference "
                     "implementation's settings on the first N tasks per family, first seed "
                     "(default 5; 0: none)")
    exp.add_argument("--physical-tasks", type=arguments.int_range(0, 1000), default=None,
                     help="the PyBullet subset of the Reacher and blocks: the first N tasks "
                     "per family, one seed, drawn over the twin's curves (default 3; 0: "
                     "none; --quick: none)")
    exp.add_argument("--parts", nargs="+", choices=PART_NAMES, default=None,
                     help="run only these parts (default: all); the report is drawn from "
                     "whatever parts --out holds")
    exp.add_argument("--workers", type=WORKERS, default=None,
                     help="local processes, or a local Ray's CPUs (default 2)")
    backend_argument(exp)
    exp.add_argument("--out", default=None,
                     help="default: out/experiments (with --quick: out/experiments_quick)")
    exp.add_argument("--reuse-unrecorded", action="store_true",
                     help="use job files that have no parameters file beside them (written "
                     "before parameters were recorded, or copied in): by default they are "
                     "refused, since their rows may be another sweep's")
    exp.add_argument("--report-only", action="store_true",
                     help="run nothing: redraw summary.md and the figures from the CSVs --out "
                     "holds (plain or .csv.gz)")
    quiet_argument(exp)
    exp.set_defaults(func=_experiments)


def _experiments(args: argparse.Namespace) -> int:
    from ltl2pddl.app.experiments import sweep

    base = sweep.QUICK if args.quick else sweep.SweepOptions()
    if args.report_only:
        return _experiments_report(args, base)
    out = arguments.output_dir(Path(args.out) if args.out else base.out, "--out")
    counter = (tuple(args.counterexample_steps) if args.counterexample_steps
               else (args.train_steps,) if args.train_steps is not None else None)
    given = {"domains": tuple(args.domains) if args.domains else None, "tasks": args.tasks,
             "seeds": args.seeds, "train_steps": args.train_steps,
             "new_steps": args.new_steps, "workers": args.workers, "every": args.every,
             "actions": args.baseline_actions, "counterexample_steps": counter,
             "sensitivity_tasks": args.sensitivity_tasks,
             "physical_tasks": args.physical_tasks, "backend": args.backend,
             "parts": tuple(dict.fromkeys(args.parts)) if args.parts else None}
    options = dataclasses.replace(base, out=out, seed=args.seed, progress=not args.quiet,
                                  reuse_unrecorded=args.reuse_unrecorded,
                                  **{k: v for k, v in given.items() if v is not None})
    from ltl2pddl.app.experiments.report import write_report

    for name, part in sweep.run(options).items():
        result = part.sweep
        again = f" ({len(result.rerun)} of them again: damaged files)" if result.rerun else ""
        print(f"{name}: {result.ran} jobs run{again}, {result.skipped} finished before, "
              f"{part.seconds:.0f} s; wrote {result.csv}")
    return _print_report(*write_report(out, options.domains), out)


def _experiments_report(args: argparse.Namespace, base: Any) -> int:
    """``--report-only``: the summary and figures of the CSVs a folder holds."""
    from ltl2pddl.app.experiments.report import REPORTED, write_report

    ran = [name for name in ("tasks", "seeds", "train_steps", "new_steps", "every",
                             "baseline_actions", "counterexample_steps", "sensitivity_tasks",
                             "physical_tasks", "parts", "workers")
           if getattr(args, name) is not None]
    if ran:
        named = ", ".join("--" + n.replace("_", "-") for n in ran)
        raise InputError(f"--report-only runs nothing, so {named} would change nothing; "
                         "leave it out")
    out = Path(args.out) if args.out else base.out
    if not out.is_dir():
        raise InputError(f"--report-only: {out} is not a folder of a sweep")
    if not any((out / n).exists() or (out / f"{n}.gz").exists() for n in REPORTED):
        raise InputError(f"--report-only: {out} holds none of {', '.join(REPORTED)} "
                         "(plain or .gz); run the sweep into it first")
    from ltl2pddl.app.experiments.domains import DOMAINS

    domains = tuple(args.domains) if args.domains else DOMAINS
    return _print_report(*write_report(out, domains), out)


def _print_report(table: str, figures: list[Path], out: Path) -> int:
    print("\nthe summary (operators to 90% success: means over tasks and seeds):\n" + table)
    print(f"\nwrote {out / 'summary.md'}" + "".join(f", {f}" for f in figures))
    return 0
