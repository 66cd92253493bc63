"""The ``ltl2pddl`` command line.

Heavy packages (torch, the environments) are imported inside the commands that
need them, so ``ltl2pddl --help`` and ``import ltl2pddl`` stay fast.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ltl2pddl.fileio import RefusingToOverwrite, atomic_write_text

LEARN_OUTPUTS = ("dataset.json", "model.json", "domain.pddl", "problem.pddl", "rules.txt")


def _learn(args: argparse.Namespace) -> int:
    from learners import learn_model
    from ltl2pddl.collect import collect_dataset
    from ltl2pddl.parsing import parse_atoms
    from ltl2pddl.pddl_export import model_to_up_problem, write_pddl
    from skills.domains import domain

    spec = domain(args.domain)
    out = Path(args.out)
    existing = [name for name in LEARN_OUTPUTS if (out / name).exists()]
    if existing and not args.force:
        raise RefusingToOverwrite(
            f"{out} already holds {', '.join(existing)}; pass --force to replace them"
        )
    world = spec.make_world(args.layout)
    init = world.reset(seed=args.seed)
    goal = parse_atoms(args.goal, world.universe) if args.goal else spec.default_goal(init)
    trajectories = args.trajectories or spec.default_trajectories
    print(f"collecting {trajectories} random trajectories of at most {args.max_steps} operators "
          f"in {args.domain} (seed {args.seed})")
    dataset = collect_dataset(
        world, trajectories, args.max_steps, seed=args.seed,
        local_probability=args.local_probability, progress=not args.quiet,
    )
    failed = sum(not t.changed for t in dataset.transitions)
    print(f"  {len(dataset)} transitions, {failed} of them failed operators")
    model = learn_model(
        dataset, method=args.method, seed=args.seed, epochs=args.epochs,
        conjunctions=args.conjunctions, progress=not args.quiet,
    )
    rules = model.format_rules()
    print(f"\nlearned {len(model.operators)} rules in {model.metadata['learning_seconds']:.1f} s "
          f"({args.method}):")
    print("  " + rules.replace("\n", "\n  "))

    exported = model_to_up_problem(model, world.universe, init, goal, name=f"{args.domain}-task")
    dataset.save(out / "dataset.json", overwrite=args.force)
    model.save(out / "model.json", overwrite=args.force)
    write_pddl(exported, out / "domain.pddl", out / "problem.pddl", overwrite=args.force)
    atomic_write_text(out / "rules.txt", rules + "\n", overwrite=args.force)
    print(f"\ngoal of problem.pddl: {' & '.join(str(a) for a in goal)}")
    print(f"wrote {', '.join(LEARN_OUTPUTS)} to {out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ltl2pddl",
        description="Learn a world's operators from random exploration, export them as PDDL, "
        "and plan for temporal-logic instructions.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    learn = sub.add_parser("learn", help="collect data, learn rules, write model and PDDL")
    learn.add_argument("--domain", default="room", help="world to explore (default: room)")
    learn.add_argument("--layout", default=None, help="named layout of the domain")
    learn.add_argument("--trajectories", type=int, default=None,
                       help="random trajectories K (default: the domain's, 50 for room)")
    learn.add_argument("--max-steps", type=int, default=100, help="operators per trajectory")
    learn.add_argument("--local-probability", type=float, default=0.5,
                       help="chance the random policy picks among the skills available where "
                       "the agent is, rather than among all groundings (default 0.5)")
    learn.add_argument("--method", choices=("lnn", "intersect"), default="lnn",
                       help="precondition learner: logic network (default) or the "
                       "cluster-and-intersect baseline")
    learn.add_argument("--epochs", type=int, default=150)
    learn.add_argument("--conjunctions", type=int, default=4)
    learn.add_argument("--seed", type=int, default=0)
    learn.add_argument("--goal", default=None,
                       help="goal atoms of problem.pddl, e.g. 'Visited(r7) & HasKey(red)' "
                       "(default: a room behind a lock)")
    learn.add_argument("--out", required=True, help="directory for the outputs")
    learn.add_argument("--force", action="store_true", help="replace existing outputs")
    learn.add_argument("--quiet", action="store_true", help="no progress bars")
    learn.set_defaults(func=_learn)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (RefusingToOverwrite, ValueError, KeyError, FileNotFoundError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"ltl2pddl {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
