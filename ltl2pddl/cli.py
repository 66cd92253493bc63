"""The ``ltl2pddl`` command line.

Heavy packages (torch, the environments) are imported inside the commands that
need them, so ``ltl2pddl --help`` and ``import ltl2pddl`` stay fast.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ltl2pddl.fileio import RefusingToOverwrite, atomic_write_text
from ltl2pddl.planning import PlannerNotAvailable

LEARN_OUTPUTS = ("dataset.json", "model.json", "domain.pddl", "problem.pddl", "rules.txt")


def _refuse_existing(out: Path, names: tuple[str, ...], force: bool) -> None:
    """Check every output before any work, so a refusal costs nothing and writes nothing."""
    existing = [name for name in names if (out / name).exists()]
    if existing and not force:
        raise RefusingToOverwrite(
            f"{out} already holds {', '.join(existing)}; pass --force to replace them"
        )


def _learn(args: argparse.Namespace) -> int:
    from learners import learn_model
    from ltl2pddl.collect import collect_dataset
    from ltl2pddl.parsing import parse_atoms
    from ltl2pddl.pddl_export import model_to_up_problem, write_pddl
    from skills.domains import domain

    spec = domain(args.domain)
    out = Path(args.out)
    _refuse_existing(out, LEARN_OUTPUTS, args.force)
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
    model.metadata["world"] = {"domain": args.domain, "layout": args.layout, "seed": args.seed}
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


SOLVE_OUTPUTS = ("domain.pddl", "problem.pddl", "plan.txt")
BENCH_ENGINES = ("fast-downward", "fast-downward-opt", "symk-opt", "enhsp", "pyperplan",
                 "ltl2pddl-vi")


def _solve(args: argparse.Namespace) -> int:
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula
    from ltl2pddl.model import LearnedModel
    from ltl2pddl.pddl_export import plan_to_ground_actions, write_pddl
    from ltl2pddl.planning import solve, up_engine_name
    from ltl2pddl.product import compile_product, execute, replay
    from skills.domains import domain

    model = LearnedModel.load(args.model)
    origin = model.metadata.get("world", {})
    domain_name = args.domain or origin.get("domain") or "room"
    layout = args.layout or origin.get("layout")
    up_engine_name(args.planner)  # a missing engine is reported before any work
    out = Path(args.out) if args.out else None
    if out is not None:
        _refuse_existing(out, SOLVE_OUTPUTS, args.force)
    world = domain(domain_name).make_world(layout)
    sig, wsig = model.signature, world.universe.signature
    if (sig.predicates, sig.operators) != (wsig.predicates, wsig.operators):
        raise ValueError(
            f"{args.model} was learned over another vocabulary than the {domain_name} world "
            f"(predicates {[p.name for p in sig.predicates]})"
        )
    init = world.reset(seed=args.seed)
    formula = parse_formula(args.formula, world.universe, semantics=args.semantics)
    automaton = ltl_to_automaton(formula, semantics=args.semantics)
    product = compile_product(model, world.universe, init, automaton,
                              name=f"{domain_name}-ltl")
    print(f"formula ({args.semantics}): {formula}")
    print(f"automaton: {len(automaton.states)} states, product adds "
          f"{product.sync_actions} sync actions")
    if out is not None:
        write_pddl(product.exported, out / "domain.pddl", out / "problem.pddl",
                   overwrite=args.force, comment=f"ltl2pddl product for: {formula}")
        print(f"product PDDL written to {out}/domain.pddl and {out}/problem.pddl")
    result = solve(product.problem, args.planner, timeout=args.timeout)
    if not result.solved:
        print(f"{args.planner}: {result.status} after {result.seconds:.1f} s ({result.message})")
        return 0 if result.status == "unsolvable" else 1
    plan = plan_to_ground_actions(product.exported, result.plan)
    check = replay(model, world.universe, init, automaton, plan)
    if not check.accepted:
        raise RuntimeError(f"the plan does not satisfy the formula in the model: {check.failure}")
    print(f"{args.planner}: plan of {len(plan)} operators in {result.seconds:.1f} s, "
          f"validated by UP's PlanValidator and by replay through the automaton")
    print(f"   {'start':<20} automaton q{check.automaton_states[0]}")
    for step, (action, q) in enumerate(zip(plan, check.automaton_states[1:], strict=True), 1):
        accept = "  (accepting)" if q in automaton.accepting else ""
        print(f"{step:3d}. {str(action):<20} automaton q{q}{accept}")
    if out is not None:
        text = "".join(f"({a.operator} {' '.join(a.args)})\n" for a in plan)
        atomic_write_text(out / "plan.txt", text, overwrite=args.force)
    if args.execute:
        run = execute(world, automaton, plan, seed=args.seed)
        verdict = "satisfied" if run.accepted else f"NOT satisfied ({run.failure})"
        print(f"executed in the {domain_name} world: formula {verdict} on the observed labels")
        return 0 if run.accepted else 1
    return 0


def _bench(args: argparse.Namespace) -> int:
    if args.what == "learning":
        import runpy

        sys.argv = ["bench_learning"]
        runpy.run_path(str(_examples() / "bench_learning.py"), run_name="__main__")
        return 0
    from ltl2pddl import benchmarks as bench

    if args.what == "routes":
        return _bench_routes(args)
    out = Path(args.out)
    names = ("planners.csv", "planners.md", "planners.png")
    _refuse_existing(out, names, args.force)
    targets = [out / n for n in names]
    print("learning the Room and blocks rules once (lifted: they hold at every size)")
    room, blocks = bench.learned_room_model(args.seed), bench.learned_blocks_model(args.seed)
    quick = args.quick
    instances = (
        bench.room_instances(room, (3, 4, 5) if quick else bench.ROOM_SIZES, args.seed)
        + bench.blocks_instances(blocks, (3, 5, 8) if quick else bench.BLOCK_COUNTS, args.seed)
        + bench.formula_instances(room, (2, 4) if quick else bench.FORMULA_LENGTHS, args.seed)
    )
    engines = args.engines or list(BENCH_ENGINES)
    print(f"{len(instances)} instances x {len(engines)} engines, {args.timeout:g} s and "
          f"{args.memory_mb} MB each")

    def show(r: bench.Record) -> None:
        detail = f"len {r.length}" if r.status == "solved" else r.message[:60]
        print(f"  {r.instance:<28} {r.engine:<18} {r.status:<10} {r.seconds:6.1f} s  {detail}",
              flush=True)

    records = bench.run_comparison(instances, engines, args.timeout, args.memory_mb, show)
    bench.write_csv(records, targets[0])
    atomic_write_text(targets[1], bench.markdown_table(records) + "\n", overwrite=True)
    bench.plot(records, targets[2])
    print("\n" + bench.markdown_table(records))
    print("\n" + bench.reading(records, args.timeout))
    print(f"\nwrote {', '.join(str(t) for t in targets)}")
    invalid = [r for r in records if r.status == "solved" and not r.valid]
    return 1 if invalid else 0


def _bench_routes(args: argparse.Namespace) -> int:
    from ltl2pddl import benchmarks as bench

    _refuse_existing(Path(args.out), ("routes.md",), args.force)
    target = Path(args.out) / "routes.md"
    room = bench.learned_room_model(args.seed)
    sizes = (3, 4, 5) if args.quick else (3, 4, 5, 6)
    lengths = (2, 3) if args.quick else (2, 3, 4, 5)
    instances = (bench.room_instances(room, sizes, args.seed)
                 + [i for i in bench.formula_instances(room, lengths, args.seed)
                    if i.family == "sequential"])
    engine = args.engines[0] if args.engines else "fast-downward-opt"
    records = bench.compare_routes(
        instances, engine, args.timeout, args.memory_mb,
        lambda r: print(f"  {r.instance:<24} {r.route:<8} compile {r.compile_seconds:5.2f} s, "
                        f"{r.actions:5d} actions, {r.status} in {r.plan_seconds:.1f} s",
                        flush=True),
    )
    table = bench.routes_table(records)
    atomic_write_text(target, table + "\n", overwrite=True)
    print("\n" + table + f"\n\nwrote {target}")
    return 0


def _examples() -> Path:
    return Path(__file__).resolve().parent.parent / "examples"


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

    solve = sub.add_parser("solve", help="plan for an LTL instruction on a learned model")
    solve.add_argument("--model", required=True, help="model.json written by `learn`")
    solve.add_argument("--formula", required=True,
                       help="LTL over the domain's atoms, e.g. 'F(Visited(r3) & F Visited(r4))'")
    solve.add_argument("--planner", default="fast-downward",
                       help="fast-downward (default), fast-downward-opt, symk-opt, enhsp, "
                       "pyperplan or ltl2pddl-vi (value iteration)")
    solve.add_argument("--semantics", choices=("cosafe", "ltlf"), default="cosafe",
                       help="co-safe LTL (default: a satisfying finite prefix) or LTLf "
                       "(finite traces, so G constraints hold along the whole plan)")
    solve.add_argument("--domain", default=None, help="world (default: the model's)")
    solve.add_argument("--layout", default=None, help="layout (default: the model's)")
    solve.add_argument("--seed", type=int, default=0, help="seed of the start state")
    solve.add_argument("--timeout", type=float, default=60.0, help="seconds (hard limit)")
    solve.add_argument("--out", default=None, help="write the product PDDL and the plan here")
    solve.add_argument("--force", action="store_true", help="replace existing outputs")
    solve.add_argument("--execute", action="store_true",
                       help="run the plan in the world and check the formula on its labels")
    solve.set_defaults(func=_solve)

    bench = sub.add_parser("bench", help="benchmarks: planners on growing instances, learning")
    bench.add_argument("what", choices=("planners", "routes", "learning"),
                       help="planners: every engine on growing instances; routes: our product "
                       "against UP's PDDL3 trajectory constraints; learning: learner figures")
    bench.add_argument("--engines", nargs="*", default=None,
                       help="planners: all six by default; routes: fast-downward-opt")
    bench.add_argument("--timeout", type=float, default=60.0)
    bench.add_argument("--memory-mb", type=int, default=4096)
    bench.add_argument("--seed", type=int, default=0)
    bench.add_argument("--quick", action="store_true", help="small sizes only")
    bench.add_argument("--out", default="out/bench")
    bench.add_argument("--force", action="store_true")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (RefusingToOverwrite, ValueError, KeyError, FileNotFoundError,
            PlannerNotAvailable) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"ltl2pddl {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
