"""The ``ltl2pddl`` command line.

Heavy packages (torch, the environments) are imported inside the commands that
need them, so ``ltl2pddl --help`` and ``import ltl2pddl`` stay fast.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from ltl2pddl.engines.solve import PlannerNotAvailable
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

if TYPE_CHECKING:
    from ltl2pddl.app.domains import DomainSpec
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.symbols import GroundAction
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.data.dataset import Dataset

LEARN_OUTPUTS = ("dataset.json", "model.json", "domain.pddl", "problem.pddl", "rules.txt")


def _refuse_existing(out: Path, names: tuple[str, ...], force: bool) -> None:
    """Check every output before any work, so a refusal costs nothing and writes nothing."""
    existing = [name for name in names if (out / name).exists()]
    if existing and not force:
        raise RefusingToOverwrite(
            f"{out} already holds {', '.join(existing)}; pass --force to replace them"
        )


def _world_factory(spec: DomainSpec, args: argparse.Namespace, disturbance: float = 0.0
                   ) -> Callable[[], SymbolicWorld]:
    """A picklable world factory (parallel collection builds one world per process).
    ``disturbance`` is for execution only: data are never collected with it."""
    if spec.simulated:
        return functools.partial(spec.make_world, args.layout, controller=args.controller,
                                 policy=args.policy, disturbance=disturbance)
    if disturbance:
        raise ValueError(f"--disturb applies to simulated worlds; {spec.name} has none")
    return functools.partial(spec.make_world, args.layout)


def _collect(spec: DomainSpec, args: argparse.Namespace,
             make_world: Callable[[], SymbolicWorld], world: SymbolicWorld) -> Dataset:
    """The paper's random exploration; simulated worlds in parallel processes."""
    from ltl2pddl.data.collect import collect_dataset, collect_parallel

    trajectories = args.trajectories or spec.default_trajectories
    workers = args.workers or (min(2, os.cpu_count() or 1) if spec.simulated else 1)
    print(f"collecting {trajectories} random trajectories of at most {args.max_steps} operators "
          f"in {spec.name} (seed {args.seed}"
          + (f", {workers} worker processes)" if workers > 1 else ")"))
    if spec.simulated or workers > 1:
        return collect_parallel(
            make_world, trajectories, args.max_steps, seed=args.seed,
            local_probability=args.local_probability, workers=workers,
            progress=not args.quiet)
    return collect_dataset(world, trajectories, args.max_steps, seed=args.seed,
                           local_probability=args.local_probability, progress=not args.quiet)


def _learn(args: argparse.Namespace) -> int:
    from learners import learn_model
    from ltl2pddl.app.domains import domain
    from ltl2pddl.io.atoms import parse_atoms
    from ltl2pddl.io.pddl_writer import model_to_up_problem, write_pddl

    spec = domain(args.domain)
    out = Path(args.out)
    _refuse_existing(out, LEARN_OUTPUTS, args.force)
    make_world = _world_factory(spec, args)
    world = make_world()
    init = world.reset(seed=args.seed)
    goal = parse_atoms(args.goal, world.universe) if args.goal else spec.default_goal(init)
    dataset = _collect(spec, args, make_world, world)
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


def _check_vocabulary(model: LearnedModel, world: SymbolicWorld, path: str | Path,
                      world_name: str) -> None:
    """A model is only meaningful in a world with its predicates and operators."""
    sig, wsig = model.signature, world.universe.signature
    if (sig.predicates, sig.operators) != (wsig.predicates, wsig.operators):
        raise ValueError(
            f"{path} was learned over another vocabulary than the {world_name} world "
            f"(predicates {[p.name for p in sig.predicates]})"
        )


def _solve(args: argparse.Namespace) -> int:
    from ltl2pddl.app.domains import domain
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.engines.solve import solve, up_engine_name
    from ltl2pddl.execution.replay import execute, replay
    from ltl2pddl.io.pddl_writer import write_pddl
    from ltl2pddl.io.plans import plan_to_ground_actions
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula

    model = LearnedModel.load(args.model)
    origin = model.metadata.get("world", {})
    domain_name = args.domain or origin.get("domain") or "room"
    layout = args.layout or origin.get("layout")
    up_engine_name(args.planner)  # a missing engine is reported before any work
    out = Path(args.out) if args.out else None
    if out is not None:
        _refuse_existing(out, SOLVE_OUTPUTS, args.force)
    world = domain(domain_name).make_world(layout)
    _check_vocabulary(model, world, args.model, domain_name)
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


RUN_DEFAULT_MODEL = "out/{domain}/model.json"


def _run(args: argparse.Namespace) -> int:
    """Follow an instruction in the domain's (simulated) world, end to end."""
    from learners import learn_model
    from ltl2pddl.app.domains import domain
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.world import RenderedWorld
    from ltl2pddl.engines.solve import up_engine_name
    from ltl2pddl.execution.follow import Observer, Step, follow
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula

    up_engine_name(args.planner)  # a missing engine is reported before any work
    spec = domain(args.domain)
    if spec.executes_in is not None:
        spec = domain(spec.executes_in)
    gif = Path(args.gif) if args.gif else None
    frames = Path(args.frames) if args.frames else None
    if gif is not None and gif.exists() and not args.force:
        raise RefusingToOverwrite(f"{gif} already exists; pass --force to replace it")
    if frames is not None and frames.exists() and any(frames.glob("frame_*.png")) \
            and not args.force:
        raise RefusingToOverwrite(f"{frames} already holds frames; pass --force to replace them")
    model_path = Path(args.model or RUN_DEFAULT_MODEL.format(domain=spec.name))
    make_world = _world_factory(spec, args)
    world = _world_factory(spec, args, args.disturb)()
    formula = parse_formula(args.formula, world.universe, semantics=args.semantics)
    automaton = ltl_to_automaton(formula, semantics=args.semantics)
    if model_path.exists():
        model = LearnedModel.load(model_path)
        _check_vocabulary(model, world, model_path, spec.name)
        print(f"model: {model_path} ({len(model.operators)} rules)")
    else:
        print(f"no model at {model_path}: learning one in {spec.name} first"
              + (" (K=100 takes about 15 min on 2 cores; --trajectories 10 already gives "
                 "the blocks rules)" if spec.simulated and not args.trajectories else ""))
        dataset = _collect(spec, args, make_world, world)
        model = learn_model(dataset, seed=args.seed, progress=not args.quiet)
        model.metadata["world"] = {"domain": spec.name, "layout": args.layout,
                                   "seed": args.seed}
        model.save(model_path)
        print(f"learned {len(model.operators)} rules in "
              f"{model.metadata['learning_seconds']:.1f} s, saved to {model_path}:")
        print("  " + model.format_rules().replace("\n", "\n  "))
    print(f"formula ({args.semantics}): {formula}")
    print(f"automaton: {len(automaton.states)} states, accepting "
          f"{', '.join(f'q{q}' for q in sorted(automaton.accepting))}")

    recorder = None
    if gif is not None or frames is not None:
        from skills.recording import FrameRecorder

        if not isinstance(world, RenderedWorld):
            raise ValueError(f"the {spec.name} world does not render; drop --gif/--frames")
        recorder = FrameRecorder()
        world.recorder = recorder

    def planned(plan: tuple[GroundAction, ...], seconds: float, replan: int) -> None:
        what = "plan" if replan == 0 else f"replan {replan}"
        print(f"{what}: {len(plan)} operators from {args.planner} in {seconds:.1f} s: "
              + ", ".join(map(str, plan)))

    def executed(step: Step) -> None:
        accept = "  accepting" if step.automaton_state in automaton.accepting else ""
        verdict = "ok" if not step.surprise else (
            "SKILL FAILED, world restored" if not step.success else "UNEXPECTED OUTCOME")
        print(f"  {str(step.action):<22} {verdict:<28} automaton q{step.automaton_state}"
              f"{accept}  ({step.seconds:.2f} s)", flush=True)
        if step.surprise and step.success:
            gained = sorted(map(str, step.observed - step.expected))
            lost = sorted(map(str, step.expected - step.observed))
            print("      the model expected otherwise: "
                  + ", ".join([f"+{a}" for a in gained] + [f"-{a}" for a in lost]))
        if recorder is not None:
            recorder.caption = f"after {step.action}: automaton q{step.automaton_state}{accept}"

    def starting(action: GroundAction, q: int) -> None:
        if recorder is not None:
            recorder.caption = f"{action}   (automaton q{q})"

    observer = Observer(planned=planned, starting=starting, executed=executed)
    if recorder is not None:
        recorder.caption = f"{formula}"
    costs = _edge_costs(spec, args, world)
    print("edge costs: " + ("the reaching policy's critic, recomputed at every (re)plan"
                            if costs is not None else "unit (plan length)"))
    result = follow(world, model, automaton, args.planner, seed=args.seed,
                    timeout=args.timeout, max_replans=args.max_replans, observer=observer,
                    costs=costs)
    verdict = "satisfied" if result.accepted else f"NOT satisfied: {result.failure}"
    print(f"instruction {verdict} on the world's labels after {result.operators} operators, "
          f"{result.replans} replans, {result.seconds:.1f} s "
          f"({result.planning_seconds:.1f} s planning)")
    if recorder is not None and isinstance(world, RenderedWorld):
        recorder.caption = ("done: satisfied" if result.accepted else "stopped: not satisfied")
        recorder.add(world.render())
        if frames is not None:
            paths = recorder.write_pngs(frames, overwrite=args.force)
            print(f"wrote {len(paths)} frames to {frames}/")
        if gif is not None:
            recorder.write_gif(gif, overwrite=args.force)
            print(f"wrote {gif} ({len(recorder.frames)} frames)")
    close = getattr(world, "close", None)
    if callable(close):
        close()
    return 0 if result.accepted else 1


def _train_skill(args: argparse.Namespace) -> int:
    """Retrain the reaching policy and report how well it, and the skills built on it, do."""
    from skills.blocks.reach import THRESHOLD, train_reach_policy

    out = Path(args.out)
    if out.exists() and not args.force:  # before minutes of training, not after
        raise RefusingToOverwrite(f"{out} already exists; pass --force to replace it")
    print(f"training SAC + HER to reach within {1000 * THRESHOLD:.0f} mm, {args.steps} steps "
          f"(seed {args.seed})")
    report = train_reach_policy(args.steps, seed=args.seed, path=out, progress=not args.quiet,
                                overwrite=args.force)
    print(f"trained in {report.seconds:.0f} s; reaches {100 * report.success_rate:.0f}% of 100 "
          f"held-out targets; saved to {report.path}")
    if args.skill_trials:
        from skills.blocks.evaluation import OPERATORS, skill_trials
        from skills.blocks.pybullet_world import BulletBlocksWorld

        world = BulletBlocksWorld(4, controller="learned", policy_path=out)
        for op in OPERATORS:
            r = skill_trials(world, op, args.skill_trials, seed=args.seed,
                             progress=not args.quiet)
            print(f"  {op:<11} {r.successes}/{r.trials} from random applicable states")
        world.close()
    print(f"use it with: ltl2pddl run --policy {out} ...")
    return 0


COSTLESS_ENGINES = ("pyperplan", "ltl2pddl-vi")
"""Engines that cannot minimise action costs given as PDDL functions."""


def _edge_costs(spec: DomainSpec, args: argparse.Namespace, world: SymbolicWorld
                ) -> Callable[[], Callable[[GroundAction], float]] | None:
    """``--costs critic`` (the default where it applies) or unit costs."""
    choice = args.costs or ("critic" if spec.simulated and args.planner not in COSTLESS_ENGINES
                            else "unit")
    if choice == "unit":
        return None
    if not spec.simulated:
        raise ValueError(f"--costs critic needs a world executed by the learned skills; "
                         f"{spec.name} has none (use --costs unit)")
    if args.planner in COSTLESS_ENGINES:
        raise ValueError(f"{args.planner} cannot minimise action costs; pass --costs unit or "
                         "use fast-downward, fast-downward-opt, symk-opt or enhsp")
    from skills.blocks.controllers import PolicyController
    from skills.blocks.costs import critic_costs
    from skills.blocks.pybullet_world import BulletBlocksWorld

    assert isinstance(world, BulletBlocksWorld)
    controller = world.controller
    if not isinstance(controller, PolicyController):  # IK executes, the critic still prices
        controller = PolicyController.load(args.policy)
    return functools.partial(critic_costs, world, controller)


def _bench(args: argparse.Namespace) -> int:
    scripts = {"learning": "bench_learning.py", "skills": "bench_skills.py",
               "blocks-learning": "learn_blocks_pybullet.py", "blocks-tasks": "blocks_tasks.py"}
    if args.what in scripts:
        import runpy

        script = _examples() / scripts[args.what]
        sys.argv = [script.stem] + (["--force"] if args.force and args.what == "blocks-learning"
                                    else [])
        try:
            runpy.run_path(str(script), run_name="__main__")
        except SystemExit as done:
            if isinstance(done.code, str):
                print(f"ltl2pddl bench {args.what}: error: {done.code}", file=sys.stderr)
                return 2
            return int(done.code or 0)
        return 0
    from ltl2pddl.app.bench import planners as bench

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
    from ltl2pddl.app.bench import planners as bench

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


def _skill_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", choices=("learned", "ik"), default="learned",
                        help="simulated worlds: skills driven by the SAC+HER reaching policy "
                        "(default) or by the scripted IK fallback")
    parser.add_argument("--policy", default=None,
                        help="reaching policy .zip (default: the one shipped in the package; "
                        "`ltl2pddl train-skill` makes another)")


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
    learn.add_argument("--workers", type=int, default=None,
                       help="collection processes (default: 2 for simulated worlds, else 1)")
    _skill_arguments(learn)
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

    run = sub.add_parser("run", help="follow an LTL instruction in the (simulated) world: "
                         "learn or load the model, plan, execute with the skills, replan")
    run.add_argument("--domain", default="blocks",
                     help="blocks (executed by the Panda in PyBullet, default) or room")
    run.add_argument("--formula", required=True,
                     help="LTL over the domain's atoms, e.g. 'F(On(red,blue) & F On(green,red))'")
    run.add_argument("--model", default=None,
                     help="model.json to use; learned and saved there if missing "
                     f"(default: {RUN_DEFAULT_MODEL})")
    run.add_argument("--layout", default=None, help="blocks: the block count, 3..6 (default 4)")
    run.add_argument("--seed", type=int, default=0, help="seed of the start state (and learning)")
    run.add_argument("--planner", default="fast-downward", help="any engine `solve` takes")
    run.add_argument("--semantics", choices=("cosafe", "ltlf"), default="cosafe")
    run.add_argument("--timeout", type=float, default=60.0, help="seconds per planner call")
    run.add_argument("--max-replans", type=int, default=10)
    run.add_argument("--disturb", type=float, default=0.0, metavar="P",
                     help="blocks: after each successful skill, with probability P someone "
                     "else moves a cube (to watch the run replan)")
    run.add_argument("--costs", choices=("critic", "unit"), default=None,
                     help="edge costs: the reaching policy's critic (default for blocks) or "
                     "unit (shortest plan)")
    run.add_argument("--gif", default=None, help="write an animated GIF of the run here")
    run.add_argument("--frames", default=None, help="write the PNG frames into this folder")
    run.add_argument("--force", action="store_true", help="replace an existing GIF or frames")
    run.add_argument("--quiet", action="store_true", help="no progress bars")
    run.add_argument("--trajectories", type=int, default=None,
                     help="learning: random trajectories K (default 100)")
    run.add_argument("--max-steps", type=int, default=100, help="learning: steps per trajectory")
    run.add_argument("--local-probability", type=float, default=0.5)
    run.add_argument("--workers", type=int, default=None, help="learning: processes")
    _skill_arguments(run)
    run.set_defaults(func=_run)

    train = sub.add_parser("train-skill", help="retrain the Panda's reaching policy (SAC + HER) "
                           "that the blocks skills are composed from")
    train.add_argument("--steps", type=int, default=40_000,
                       help="environment steps (default 40000: about 98%% of targets at 5 mm)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--out", default="out/skills/reach_sac.zip",
                       help="where to save the policy (default: out/skills/reach_sac.zip; the "
                       "package's own is skills/blocks/data/reach_sac.zip)")
    train.add_argument("--skill-trials", type=int, default=20,
                       help="then run each skill this many times with it (0: skip)")
    train.add_argument("--force", action="store_true", help="replace an existing file")
    train.add_argument("--quiet", action="store_true", help="no progress bars")
    train.set_defaults(func=_train_skill)

    bench = sub.add_parser("bench", help="benchmarks: planners on growing instances, learning")
    bench.add_argument("what", choices=("planners", "routes", "learning", "skills",
                                        "blocks-learning", "blocks-tasks"),
                       help="planners: every engine on growing instances; routes: our product "
                       "against UP's PDDL3 trajectory constraints; learning: learner figures; "
                       "skills: blocks skill success, learned vs IK; blocks-learning: K=100 "
                       "PyBullet trajectories; blocks-tasks: 50 random LTL tasks per family "
                       "executed in PyBullet (each runs the example script of that name)")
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
