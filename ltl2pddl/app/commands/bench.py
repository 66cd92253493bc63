"""``ltl2pddl bench <what>``: one sub-command per benchmark, each with the options it uses."""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_text

if TYPE_CHECKING:
    from ltl2pddl.app.bench.planners import Instance as PlannerInstance
    from ltl2pddl.app.bench.planners import Record as PlannerRecord
from ltl2pddl.app.options import (
    BENCH_TIMEOUT,
    COUNT,
    QUICK_TIMEOUT,
    TRUST_POLICY_HELP,
    WORKERS,
    backend_argument,
    bench_timeout_argument,
    engines_argument,
    planner_limits,
    quiet_argument,
    seed_argument,
)


def _bench_options(args: argparse.Namespace, full: Any, quick: Any, **given: Any) -> Any:
    """The benchmark's full or ``--quick`` options, with what the command line gave
    (``None``: not given) on top, and the options every benchmark takes."""
    base = quick if args.quick else full
    out = Path(args.out) if args.out else base.out
    given.update(out=arguments.output_dir(out, "--out"), force=args.force)
    if "seed" in {f.name for f in dataclasses.fields(base)}:
        given["seed"] = args.seed
    return dataclasses.replace(base, **{k: v for k, v in given.items() if v is not None})


def _noise_rates(text: str) -> tuple[float, float]:
    """``atoms=R,failures=R`` (either may be left out) as (atoms, failures)."""
    rates = {"atoms": 0.0, "failures": 0.0}
    for part in text.split(","):
        name, sep, value = part.strip().partition("=")
        if not sep or name not in rates:
            raise argparse.ArgumentTypeError(
                f"{part.strip()!r}: expected atoms=R or failures=R, e.g. atoms=0.01,failures=0.05")
        try:
            rate = float(value)
        except ValueError:
            rate = float("nan")
        if not 0.0 <= rate <= 1.0:
            raise argparse.ArgumentTypeError(
                f"{name}={value}: a probability from 0 to 1 is expected")
        rates[name] = rate
    return rates["atoms"], rates["failures"]


def _bench_learning(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import learning

    return learning.run(_bench_options(
        args, learning.LearningOptions(), learning.QUICK,
        ipc=Path(args.ipc) if args.ipc else None,
        domains=tuple(args.domains) if args.domains else None,
        methods=tuple(args.methods) if args.methods else None,
        room_seeds=args.room_seeds, trajectories=args.trajectories,
        room_tasks=args.room_tasks, learners=tuple(args.learners) if args.learners else None,
        peers=args.peers or None, seeds=args.seeds, walks=args.walks, noise=args.noise))


def _bench_skills(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import blocks_skills

    if args.domain == "room":
        return _bench_room_skills(args)
    if args.domain == "reacher":
        return _bench_reacher_skills(args)
    if any(v is not None for v in (args.blocked, args.key_trials, args.layouts)):
        raise InputError("--blocked, --key-trials and --layouts are for --domain room "
                         "(--layouts also for reacher)")
    if args.chains is not None:
        raise InputError("--chains is for --domain reacher")
    return blocks_skills.run(_bench_options(
        args, blocks_skills.SkillsOptions(), blocks_skills.QUICK, trials=args.trials,
        blocks=args.blocks, backend=args.backend, workers=args.workers,
        policy=args.policy, progress=not args.quiet))


def _bench_twin_rates(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import blocks_twin_rates

    return blocks_twin_rates.run(_bench_options(
        args, blocks_twin_rates.TwinRatesOptions(), blocks_twin_rates.QUICK,
        trajectories=args.trajectories, max_steps=args.max_steps, blocks=args.blocks,
        controller=args.controller, workers=args.workers, backend=args.backend,
        progress=not args.quiet))


def _bench_room_skills(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import room_skills

    if args.blocks is not None or args.chains is not None:
        raise InputError("--blocks is for --domain blocks, --chains for --domain reacher")
    return room_skills.run(_bench_options(
        args, room_skills.RoomSkillsOptions(), room_skills.QUICK, trials=args.trials,
        blocked=args.blocked, key_trials=args.key_trials, layouts=args.layouts,
        policy=args.policy, backend=args.backend, workers=args.workers,
        progress=not args.quiet))


def _bench_reacher_skills(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import reacher_skills

    if any(v is not None for v in (args.blocks, args.blocked, args.key_trials)):
        raise InputError("--blocks is for --domain blocks; --blocked and --key-trials for "
                         "--domain room")
    return reacher_skills.run(_bench_options(
        args, reacher_skills.ReacherSkillsOptions(), reacher_skills.QUICK, trials=args.trials,
        chains=args.chains, layouts=args.layouts, policy=args.policy,
        backend=args.backend, workers=args.workers, progress=not args.quiet))


def _bench_blocks_learning(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import blocks_learning

    return blocks_learning.run(_bench_options(
        args, blocks_learning.BlocksLearningOptions(), blocks_learning.QUICK,
        trajectories=args.trajectories, max_steps=args.max_steps, workers=args.workers,
        controller=args.controller, progress=not args.quiet))


def _bench_blocks_tasks(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import blocks_tasks

    return blocks_tasks.run(_bench_options(
        args, blocks_tasks.BlocksTasksOptions(), blocks_tasks.QUICK, tasks=args.tasks,
        model=Path(args.model) if args.model else None, planner=args.planner,
        controller=args.controller, costs=args.costs, disturb=args.disturb))


def _bench_reacher_learning(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import reacher_learning

    return reacher_learning.run(_bench_options(
        args, reacher_learning.ReacherLearningOptions(), reacher_learning.QUICK,
        trajectories=args.trajectories, max_steps=args.max_steps, seeds=args.seeds,
        dags=args.dags, workers=args.workers, controller=args.controller,
        progress=not args.quiet))


def _bench_reacher_tasks(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import reacher_tasks

    return reacher_tasks.run(_bench_options(
        args, reacher_tasks.ReacherTasksOptions(), reacher_tasks.QUICK, tasks=args.tasks,
        model=Path(args.model) if args.model else None, layout=args.layout,
        planner=args.planner, controller=args.controller, costs=args.costs))


def _bench_engines(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import engines_check

    return engines_check.run(_bench_options(
        args, engines_check.EnginesOptions(), engines_check.QUICK, tasks=args.tasks,
        engines=tuple(args.engines) if args.engines else None, timeout=args.timeout,
        progress=not args.quiet, backend=args.backend, workers=args.workers,
        encoding=args.encoding, families=tuple(args.families) if args.families else None))


def _bench_timeout(args: argparse.Namespace) -> float:
    if args.timeout is not None:
        return float(args.timeout)
    return QUICK_TIMEOUT if args.quick else BENCH_TIMEOUT


def _bench_planners(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import planners as bench
    from ltl2pddl.engines.status import PlanStatus

    args.timeout = _bench_timeout(args)
    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    names = ("planners.csv", "planners.md", "planners.png")
    _check_engine_names(args.engines)
    arguments.refuse_existing(out, names, args.force)
    targets = [out / n for n in names]
    instances = _planner_instances(args.seed, args.quick)
    engines = args.engines or list(registry.names())
    print(f"{len(instances)} instances x {len(engines)} engines, {args.timeout:g} s and "
          f"{args.memory_mb} MB each")
    from ltl2pddl.backends import backend

    records = bench.run_comparison(instances, engines, args.timeout, args.memory_mb,
                                   _show_planner_record, backend(args.backend, args.workers))
    bench.write_csv(records, targets[0])
    atomic_write_text(targets[1], bench.markdown_table(records) + "\n", overwrite=True)
    bench.plot(records, targets[2])
    print("\n" + bench.markdown_table(records))
    print("\n" + bench.reading(records, args.timeout))
    print(f"\nwrote {', '.join(str(t) for t in targets)}")
    invalid = [r for r in records if r.status == PlanStatus.INVALID
               or (r.status == PlanStatus.SOLVED and not r.valid)]
    return 1 if invalid else 0


def _check_engine_names(names: list[str] | None) -> None:
    """Every --engines name is known (a misspelt one gets the nearest), before the rules
    are learned; a known but missing engine is a row of the benchmark, not an error."""
    for name in names or ():
        registry.engine(name)


def _planner_instances(seed: int, quick: bool) -> list[PlannerInstance]:
    """Growing Room and blocks tasks and formula tasks, on rules learned once: lifted
    rules hold at every size."""
    from ltl2pddl.app.bench import planners as bench
    from ltl2pddl.app.domains import room_model, symbolic_blocks_model

    print("learning the Room and blocks rules once (lifted: they hold at every size)")
    room, blocks = room_model(seed), symbolic_blocks_model(seed)
    return (
        bench.room_instances(room, (3, 4, 5) if quick else bench.ROOM_SIZES, seed)
        + bench.blocks_instances(blocks, (3, 5, 8) if quick else bench.BLOCK_COUNTS, seed)
        + bench.formula_instances(room, (2, 4) if quick else bench.FORMULA_LENGTHS, seed,
                                  per_family=1 if quick else 3)
    )


def _show_planner_record(r: PlannerRecord) -> None:
    from ltl2pddl.engines.status import PlanStatus

    detail = f"len {r.length}" if r.status == PlanStatus.SOLVED else r.message[:60]
    print(f"  {r.instance:<28} {r.engine:<18} {r.status:<10} {r.seconds:6.1f} s  {detail}",
          flush=True)


def _bench_routes(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import planners as bench
    from ltl2pddl.app.domains import room_model

    args.timeout = _bench_timeout(args)
    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    arguments.refuse_existing(out, ("routes.md",), args.force)
    _check_engine_names(args.engines)
    target = out / "routes.md"
    room = room_model(args.seed)
    sizes = (3, 4) if args.quick else (3, 4, 5, 6)
    lengths = (2,) if args.quick else (2, 3, 4, 5)
    instances = (bench.room_instances(room, sizes, args.seed)
                 + [i for i in bench.formula_instances(room, lengths, args.seed,
                                                       subgoal="Visited")  # PDDL3 needs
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


def _bench_overhead(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import overhead
    from ltl2pddl.app.domains import room_model

    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    arguments.refuse_existing(out, ("overhead.md",), args.force)
    _check_engine_names(args.engines)
    engines = args.engines or [n for n in registry.names() if registry.installed(n)]
    sizes = (3, 4) if args.quick else overhead.SIZES
    repeat = args.repeat or (2 if args.quick else 5)
    print(f"{len(engines)} engines x {len(sizes)} Room products, {repeat} calls each way; "
          "learning the Room rules once")

    def show(r: overhead.OverheadRecord) -> None:
        print(f"  {r.engine:<18} {r.instance:<24} UP {overhead._s(r.up_seconds)} s, solve "
              f"first {r.first_seconds:.3f} s, later {r.later_seconds:.3f} s", flush=True)

    records = overhead.run(room_model(args.seed), engines, sizes, repeat,
                           _bench_timeout(args), args.seed, show)
    text = overhead.table(records) + "\n\n" + overhead.summary(records)
    atomic_write_text(out / "overhead.md", text + "\n", overwrite=True)
    print("\n" + text + f"\n\nwrote {out / 'overhead.md'}")
    return 0


def _bench_conjunctions(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import conjunctions
    from ltl2pddl.app.domains import room_model

    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    arguments.refuse_existing(out, ("conjunctions.md",), args.force)
    registry.require(args.planner)
    counts = (2, 6, 12) if args.quick else conjunctions.COUNTS
    timeout = _bench_timeout(args)
    print(f"F At(r1) & ... & F At(rn) for n in {', '.join(map(str, counts))}, both encodings, "
          f"{timeout:g} s each for the whole task; learning the Room rules once")

    def show(r: conjunctions.ConjunctionRecord) -> None:
        print(f"  n={r.conjuncts:<3} {r.encoding:<9} {r.status:<22} built in "
              f"{r.build_seconds:.2f} s", flush=True)

    records = conjunctions.run(room_model(args.seed), counts, args.planner, timeout, show)
    text = conjunctions.table(records)
    atomic_write_text(out / "conjunctions.md", text + "\n", overwrite=True)
    print("\n" + text + f"\n\nwrote {out / 'conjunctions.md'}")
    return 0


def _bench_pddl_goals(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import pddl_goals
    from ltl2pddl.app.bench.plan4past_peer import ensure_venv

    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    names = ("pddl_goals.md", "pddl_goals.csv")
    arguments.refuse_existing(out, names, args.force)
    registry.require(pddl_goals.PLANNER)
    timeout = _bench_timeout(args)
    per_family = args.tasks or (1 if args.quick else 3)
    started = time.perf_counter()
    print("reading the problems and sampling the tasks", flush=True)
    instances = pddl_goals.repo_instances(args.seed, (0,) if args.quick
                                          else pddl_goals.REPO_SIZES)
    tasks = [t for i in instances for t in pddl_goals.tasks_for(i, per_family, args.seed)]
    tasks += pddl_goals.repo_constraint_tasks(args.seed, 1 if args.quick else None)
    if args.ipc is not None:
        ipc = pddl_goals.ipc_instances(Path(args.ipc), 1 if args.quick
                                       else pddl_goals.IPC_PROBLEMS)
        tasks += [t for i in ipc for t in pddl_goals.tasks_for(i, per_family, args.seed,
                                                                  constraint_sets=per_family)]
    python = None
    if not args.no_plan4past:
        python = ensure_venv(out)
        print(f"plan4past runs in its own venv: {python}", flush=True)
    print(f"{len(tasks)} tasks ({per_family} per family and instance, and the PDDL3 "
          f"constraint sets), {timeout:g} s per compilation and per planner call; routes "
          f"{', '.join(pddl_goals.ROUTES)}", flush=True)

    def show(r: pddl_goals.GoalRecord) -> None:
        print(pddl_goals.progress_line(r), flush=True)

    def done(rows: list[pddl_goals.GoalRecord]) -> None:
        if rows:
            print(f"    agree: {rows[0].agreement}", flush=True)

    records = pddl_goals.run(tasks, timeout, python, show, done)
    header = pddl_goals.header(args.seed, per_family, timeout, args.ipc, python,
                               time.perf_counter() - started, args.quick)
    text = pddl_goals.markdown(records, header)
    atomic_write_text(out / names[0], text, overwrite=True)
    pddl_goals.write_csv(records, out / names[1])
    print("\n" + text + f"\nwrote {out / names[0]}, {out / names[1]}")
    return 1 if pddl_goals.failed(records) else 0


BENCH_OUT = "out/bench"


def add_parser(sub: Any) -> None:
    """``ltl2pddl bench <what>``: one sub-command per benchmark, each with the options it
    uses, and ``--quick`` (a small variant, a few minutes at most), ``--out``, ``--seed``
    and ``--force`` for all."""
    bench = sub.add_parser("bench", help="benchmarks: planners, learning, skills, engines",
                           description="Benchmarks; each prints its figures and writes its "
                           "table(s) into --out. --quick runs a small variant.")
    what = bench.add_subparsers(dest="what", required=True, metavar="what")
    _add_bench_planners(what)
    _add_bench_routes(what)
    _add_bench_overhead(what)
    _add_bench_conjunctions(what)
    _add_bench_formulas(what)
    _add_bench_pddl_goals(what)
    _add_bench_learning(what)
    _add_bench_skills(what)
    _add_bench_blocks_learning(what)
    _add_bench_twin_rates(what)
    _add_bench_blocks_tasks(what)
    _add_bench_reacher_learning(what)
    _add_bench_reacher_tasks(what)
    _add_bench_engines(what)
    from ltl2pddl.app.bench import adapt, startup

    adapt.add_parser(what, _bench_command)
    startup.add_parser(what, _bench_command)


def _bench_command(what: Any, name: str, help: str, func: Callable[[argparse.Namespace], int],
                   out: str = BENCH_OUT) -> argparse.ArgumentParser:
    """One benchmark's parser, with the options every benchmark takes."""
    p: argparse.ArgumentParser = what.add_parser(name, help=help, description=help)
    p.add_argument("--quick", action="store_true",
                   help="a small, fast variant (a couple of minutes)")
    p.add_argument("--out", default=None, help=f"directory for the outputs (default: {out})")
    seed_argument(p)
    p.add_argument("--force", action="store_true", help="replace existing outputs")
    p.set_defaults(func=func)
    return p


def _add_bench_planners(what: Any) -> None:
    planners = _bench_command(what, "planners", "every engine on growing Room, blocks and "
                              "formula instances: planners.{csv,md,png}", _bench_planners)
    engines_argument(planners, "default: all of " + ", ".join(registry.names()))
    planner_limits(planners)
    planners.add_argument("--workers", type=WORKERS, default=1,
                          help="planner calls at a time (default 1: no two calls share "
                          "the machine, so their times compare)")
    backend_argument(planners)


def _add_bench_routes(what: Any) -> None:
    routes = _bench_command(what, "routes", "our product against UP's PDDL3 trajectory "
                            "constraints: routes.md", _bench_routes)
    engines_argument(routes, "the first is used (default: fast-downward-opt)")
    planner_limits(routes)


def _add_bench_overhead(what: Any) -> None:
    overhead = _bench_command(what, "overhead", "what a planner call costs besides planning: "
                              "solve against the engine called in-process through UP, on "
                              "Room products of growing size: overhead.md", _bench_overhead)
    engines_argument(overhead, "default: every installed one of " + ", ".join(registry.names()))
    overhead.add_argument("--repeat", type=arguments.int_range(1, 100), default=None,
                          help="calls each way per cell (default 5, quick 2)")
    bench_timeout_argument(overhead, "seconds per planner call")


def _add_bench_conjunctions(what: Any) -> None:
    conj = _bench_command(what, "conjunctions", "instructions whose automaton explodes (n "
                          "eventualities: 2^n states), with one automaton and with one per "
                          "conjunct side by side: conjunctions.md", _bench_conjunctions)
    conj.add_argument("--planner", default="fast-downward", help="default: %(default)s")
    bench_timeout_argument(conj, "seconds per task, translation and compilation included")


def _add_bench_formulas(what: Any) -> None:
    from ltl2pddl.app.bench import formulas

    p = _bench_command(what, "formulas", "instructions as they grow: families x n atoms "
                       "(2 ... 64) on Room and blocks, every encoding and plan4past, LAMA "
                       "and an optimal planner, every plan checked: formulas.{md,csv} and a "
                       "plot per domain", _bench_formulas)
    p.add_argument("--families", nargs="+", choices=formulas.FAMILIES, default=None,
                   help="default: all")
    p.add_argument("--sizes", type=arguments.int_list(2, 256), default=None,
                   help="atoms per instruction, comma-separated (default "
                   f"{','.join(map(str, formulas.SIZES))}; quick "
                   f"{','.join(map(str, formulas.QUICK_SIZES))})")
    p.add_argument("--domains", nargs="+", choices=formulas.DOMAINS, default=None,
                   help="default: both (quick: room)")
    p.add_argument("--no-plan4past", action="store_true",
                   help="leave out plan4past (no venv is built)")
    bench_timeout_argument(p, "seconds per compilation and per planner call")


def _bench_formulas(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import formulas
    from ltl2pddl.app.bench.plan4past_peer import ensure_venv

    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    domains = args.domains or (("room",) if args.quick else formulas.DOMAINS)
    names = ("formulas.md", "formulas.csv", *(f"formulas_{d}.png" for d in domains))
    arguments.refuse_existing(out, names, args.force)
    for planner in formulas.PLANNERS:
        registry.require(planner)
    timeout = _bench_timeout(args)
    sizes = args.sizes or (formulas.QUICK_SIZES if args.quick else formulas.SIZES)
    families = args.families or formulas.FAMILIES
    python = None if args.no_plan4past else ensure_venv(out)
    started = time.perf_counter()
    records: list[formulas.FormulaRecord] = []
    for domain in domains:
        print(f"{domain}: learning the model and exporting its problem", flush=True)
        tasks = formulas.tasks(formulas.instance(domain, args.seed), families, sizes)
        for n, task in tasks:
            print(f"{domain} {task.family} n={n}: {task.text[:90]}", flush=True)
            records += formulas.run_task(n, task, timeout, python, lambda r: print(
                f"    {r.route:14} {r.planner:28} {r.status:11} compile "
                f"{formulas._cell(r.compile_seconds, 3)} s, plan "
                f"{formulas._cell(r.plan_seconds)} s (search "
                f"{formulas._cell(r.search_seconds, 3)} s), length "
                f"{formulas._cell(r.length)}", flush=True))
    minutes = (time.perf_counter() - started) / 60
    targets = formulas.targets(records)
    disagree = formulas.disagreements(records)
    text = "\n".join([
        f"# bench formulas ({'quick' if args.quick else 'full'}, seed {args.seed})", "",
        f"Families {', '.join(families)}; n = {', '.join(map(str, sizes))}; domains "
        f"{', '.join(domains)}; {timeout:g} s per compilation and per planner call; "
        f"{minutes:.1f} min in all. plan4past: "
        f"{'left out' if python is None else f'0.1.0 in its venv ({python})'}.", "",
        "## Targets", "", *(f"- {t}" for t in targets), "",
        "Compile s: the instruction into the problem (ours in process; plan4past's own "
        "work, in its venv). Plan s: the whole planner call, its process, Fast Downward's "
        "translator and search. Search s: the search alone, as Fast Downward prints it, "
        f"which the targets compare (ties within {formulas.TIE_SECONDS:g} s).", "",
        "## Agreement", "",
        "- optimal lengths: " + ("all routes agree" if not disagree
                                 else "; ".join(disagree)), "",
        "## LAMA, each route", "", formulas.summary(records), "",
        "## All rows", "", formulas.table(records), ""])
    atomic_write_text(out / names[0], text, overwrite=True)
    formulas.write_csv(records, out / names[1])
    for domain in domains:
        formulas.plot(records, out / f"formulas_{domain}.png", domain)
    print("\n".join(["", *targets, f"optimal lengths: {disagree or 'all agree'}",
                     f"wrote {', '.join(str(out / n) for n in names)}"]))
    return 1 if formulas.failures(records) or disagree else 0


def _add_bench_pddl_goals(what: Any) -> None:
    goals = _bench_command(what, "pddl-goals", "temporal goals on PDDL domains: our product "
                           "(one automaton or one per conjunct) against UP's PDDL3 route and "
                           "plan4past, all with optimal planners, every plan checked on the "
                           "original problem: pddl_goals.{md,csv}", _bench_pddl_goals)
    goals.add_argument("--ipc", default=None, metavar="DIR",
                       help="also each domain folder of DIR (domain.pddl and problems), its "
                       "two smallest problems (quick: one)")
    goals.add_argument("--tasks", type=arguments.int_range(1, 100), default=None,
                       help="sampled instructions per family and instance, and constraint "
                       "sets per IPC problem (default 3, quick 1)")
    goals.add_argument("--no-plan4past", action="store_true",
                       help="leave plan4past out (it needs its own venv, built from PyPI "
                       "under --out on first use)")
    bench_timeout_argument(goals, "seconds per compilation and per planner call")


def _add_bench_learning(what: Any) -> None:
    learning = _bench_command(what, "learning", "learning time and held-out accuracy on Room "
                              "(K=50) and, with --ipc, on random walks of IPC domains: "
                              "learning.md; the sweep over K on the tests' PDDL domains (and "
                              "the IPC ones), every learner judged from its PDDL domain: "
                              "learning-pddl.{md,csv}", _bench_learning)
    learning.add_argument("--ipc", default=None, metavar="DIR",
                          help="a folder of domain folders, each with domain.pddl and "
                          "problem files (without it: Room and the tests' domains)")
    learning.add_argument("--domains", nargs="*", default=None,
                          help="room, the tests' PDDL domains (blocks porter lift transport "
                          "doors) and/or folders of --ipc (default: all)")
    learning.add_argument("--methods", nargs="*", choices=("lnn", "intersect"), default=None,
                          help="learners of the Room and IPC rows (default: both)")
    learning.add_argument("--learners", nargs="*", default=None,
                          choices=("lnn", "lnn-unsafe", "intersect", "sam", "macq"),
                          help="learners of the sweep (default: lnn lnn-unsafe intersect)")
    learning.add_argument("--peers", action="store_true",
                          help="the sweep also runs the peers sam and macq (in their venv)")
    learning.add_argument("--seeds", type=arguments.int_range(1, 1000), default=None,
                          help="the sweep's seeds --seed, --seed+1, ... (default 3, quick 1)")
    learning.add_argument("--walks", type=arguments.int_list(1, 100_000), default=None,
                          metavar="K,K,...",
                          help="the sweep's K, walks per training problem (default "
                          "5,10,20,50,100; quick 5,20,50)")
    learning.add_argument("--noise", type=_noise_rates, default=None,
                          metavar="atoms=R,failures=R",
                          help="corrupt the sweep's training data: each observed atom "
                          "flipped with probability R (atoms), successes recorded as "
                          "failed (failures); e.g. atoms=0.01 or failures=0.05")
    learning.add_argument("--room-seeds", type=arguments.int_range(1, 1000), default=None,
                          help="Room runs, seeds --seed, --seed+1, ... (default 3, quick 1)")
    learning.add_argument("--trajectories", type=COUNT, default=None,
                          help="Room's K (default 50)")
    learning.add_argument("--room-tasks", type=arguments.int_range(1, 1000), default=None,
                          help="Room instructions planned and executed per learned model "
                          "(default 10, quick 5)")


def _add_bench_skills(what: Any) -> None:
    skills = _bench_command(what, "skills", "skill success: blocks in PyBullet, learned "
                            "policy vs IK (skills.md); --domain room, the learned FromTo "
                            "controller vs shortest paths (room_skills.md); --domain reacher, "
                            "the learned reaching policy vs IK (reacher_skills.md)",
                            _bench_skills)
    skills.add_argument("--domain", choices=("blocks", "room", "reacher"), default="blocks")
    skills.add_argument("--trials", type=COUNT, default=None,
                        help="blocks: per operator and controller (default 100, quick 5); "
                        "room: passable trials per controller (default 1000, quick 100); "
                        "reacher: single reaches per controller (default 200, quick 20)")
    skills.add_argument("--chains", type=COUNT, default=None,
                        help="reacher: chains of five visits per controller (default 50, "
                        "quick 5)")
    skills.add_argument("--blocked", type=arguments.int_range(0, 100_000), default=None,
                        help="room: blocked trials per controller (default 1000, quick 100)")
    skills.add_argument("--key-trials", type=arguments.int_range(0, 100_000), default=None,
                        help="room: passable trials from states with a key lying in the room "
                        "(default 200, quick 20)")
    skills.add_argument("--layouts", type=arguments.int_range(0, 10_000), default=None,
                        help="room: random layouts to draw trials from (default 50, quick 5); "
                        "reacher: ball layouts (default 10, quick 2)")
    skills.add_argument("--blocks", type=arguments.int_range(3, 6), default=None,
                        help="cubes, 3..6 (default 4)")
    skills.add_argument("--policy", default=None,
                        help="the learned policy's .json (default: shipped)")
    skills.add_argument("--workers", type=WORKERS, default=None,
                        help="trial jobs at a time (default 1): blocks, a controller and "
                        "operator each; room and reacher, a controller each")
    backend_argument(skills)
    skills.add_argument("--trust-policy", action="store_true", help=TRUST_POLICY_HELP)
    quiet_argument(skills)


def _add_bench_blocks_learning(what: Any) -> None:
    blearn = _bench_command(what, "blocks-learning", "the paper's blocks learning in PyBullet "
                            "(K=100, quick 6): model.json, dataset.jsonl", _bench_blocks_learning,
                            out="out/blocks-pybullet")
    blearn.add_argument("--trajectories", type=COUNT, default=None)
    blearn.add_argument("--max-steps", type=COUNT, default=None)
    blearn.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    blearn.add_argument("--controller", choices=("learned", "ik"), default=None)
    quiet_argument(blearn)


def _add_bench_twin_rates(what: Any) -> None:
    rates = _bench_command(what, "twin-rates", "how often the Panda's skills fail in random "
                           "walks in PyBullet where the true semantics says they succeed: the "
                           "blocks twin's failure rates (twin_rates.md, twin_rates.json)",
                           _bench_twin_rates)
    rates.add_argument("--trajectories", type=COUNT, default=None,
                       help="random walks, one job each (default 60, quick 2)")
    rates.add_argument("--max-steps", type=COUNT, default=None,
                       help="applicable operators per walk (default 50, quick 10)")
    rates.add_argument("--blocks", type=arguments.int_range(3, 6), default=None,
                       help="cubes, 3..6 (default 4)")
    rates.add_argument("--controller", choices=("learned", "ik"), default=None)
    rates.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    backend_argument(rates)
    quiet_argument(rates)


def _add_bench_blocks_tasks(what: Any) -> None:
    tasks = _bench_command(what, "blocks-tasks", "random LTL tasks per family executed in "
                           "PyBullet (50, quick 2): blocks_tasks.{md,csv}", _bench_blocks_tasks)
    tasks.add_argument("--tasks", type=COUNT, default=None, help="per family")
    tasks.add_argument("--model", default=None,
                       help="learned blocks model (default: out/blocks-pybullet/model.json; "
                       "where it is missing, --quick learns a small one and keeps it in --out)")
    tasks.add_argument("--planner", default=None, help="default: fast-downward")
    tasks.add_argument("--controller", choices=("learned", "ik"), default=None)
    tasks.add_argument("--costs", choices=("critic", "unit"), default=None,
                       help="edge costs: the reaching policy's critic (default) or unit")
    tasks.add_argument("--disturb", type=arguments.probability, default=None, metavar="P",
                       help="after each successful skill, someone else moves a cube with "
                       "probability P (replanning under surprises)")


def _add_bench_reacher_learning(what: Any) -> None:
    rlearn = _bench_command(what, "reacher-learning", "the Reacher's rules learned in PyBullet "
                            "(K=100) for 5 ball layouts with the paper's precedences and 5 "
                            "random precedence DAGs, checked against the true semantics: "
                            "reacher_learning.md, model.json, dataset.jsonl",
                            _bench_reacher_learning, out="out/reacher")
    rlearn.add_argument("--trajectories", type=COUNT, default=None, help="K (default 100)")
    rlearn.add_argument("--max-steps", type=COUNT, default=None,
                        help="operators per trajectory (default 100)")
    rlearn.add_argument("--seeds", type=arguments.int_range(0, 1000), default=None,
                        help="runs with the paper's precedences, ball layouts --seed, "
                        "--seed+1, ... (default 5)")
    rlearn.add_argument("--dags", type=arguments.int_range(0, 1000), default=None,
                        help="runs with random precedence DAGs dag-<--seed>, ... (default 5)")
    rlearn.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    rlearn.add_argument("--controller", choices=("learned", "ik"), default=None)
    quiet_argument(rlearn)


def _add_bench_reacher_tasks(what: Any) -> None:
    tasks = _bench_command(what, "reacher-tasks", "random LTL tasks over the At atoms per "
                           "family executed by the Reacher in PyBullet (50, quick 3): "
                           "reacher_tasks.{md,csv}", _bench_reacher_tasks)
    tasks.add_argument("--tasks", type=COUNT, default=None, help="per family")
    tasks.add_argument("--model", default=None,
                       help="learned Reacher model (default: out/reacher/model.json; where it "
                       "is missing, --quick learns a small one and keeps it in --out)")
    tasks.add_argument("--layout", default=None,
                       help="default, a ball-layout seed N or dag-N (the model's precedences)")
    tasks.add_argument("--planner", default=None, help="default: fast-downward-opt")
    tasks.add_argument("--controller", choices=("learned", "ik"), default=None)
    tasks.add_argument("--costs", choices=("critic", "unit"), default=None,
                       help="edge costs: the reaching policy's critic (default) or unit")


def _add_bench_engines(what: Any) -> None:
    engines = _bench_command(what, "engines", "every engine on sampled Room tasks, checked "
                             "against BFS (100 per family, quick 1): engines.{md,csv}",
                             _bench_engines)
    engines.add_argument("--tasks", type=COUNT, default=None, help="per family")
    engines_argument(engines)
    engines.add_argument("--timeout", type=arguments.positive_seconds, default=None,
                         help="seconds per planner call")
    engines.add_argument("--workers", type=WORKERS, default=None,
                         help="tasks at a time (default 1)")
    from ltl2pddl.ltl.conjunction import ENCODINGS

    engines.add_argument("--encoding", choices=ENCODINGS, default=None,
                         help="how the instructions go into the products (default single; "
                         "BFS, the reference, reads Spot's automaton)")
    engines.add_argument("--families", nargs="+",
                         choices=("sequential", "or_sequential", "recursive", "ltlf"),
                         default=None, help="task families (default: the paper's three; "
                         "ltlf: G, U and X under LTLf)")
    backend_argument(engines)
    quiet_argument(engines)
