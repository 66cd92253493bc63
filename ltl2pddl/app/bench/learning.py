"""Learning benchmark: do the learned rules give valid plans? And time and accuracy.

The headline is plan validity, not accuracy: a model can predict 99.8% of held-out
transitions and still be useless for planning, when what it gets wrong is exactly what
a planner exploits (the intersect baseline, which cannot learn a negative precondition,
walks through locked doors: tests/pddl/doors.pddl).

Room: K random trajectories of 100 operators per seed; plans for sampled sequential
instructions over ``At(X)`` (Fast Downward on the learned rules), each executed in the
Room world with the automaton reading the world's labels; held-out accuracy on 1000
transitions of the held-out seed (failed operators included), and the rules' size.
IPC (only with a folder of domains, ``ipc``): 20 random walks of 100 steps on each of
the first three problems of a domain folder; accuracy on 5 held-out walks per problem;
then every problem is solved with Fast Downward on the exported domain and the plan is
checked by UP's PlanValidator on the *original* domain. The IPC set is an input of the
benchmark, never part of the project: without it only the Room rows are produced.

The sweep (``pddl_learning``, its own tables ``learning-pddl.md``/``.csv``): the tests'
PDDL domains (and, with ``ipc``, the IPC folders as ``ipc/<name>``) at K = 5 ... 100 walks
and several seeds, every learner (ours, and with ``peers`` SAM and macq) judged by one
evaluator from its domain's PDDL text. ``domains`` selects for both: ``room`` the Room rows,
a test domain's name the sweep on it, an IPC folder's name its row here and its sweep (a
name that is both, ``blocks``, selects both); no ``domains``, everything.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.arguments import system_tree
from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import BenchOptions
from ltl2pddl.app.options import COUNT
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.errors import InputError, Ltl2pddlError, UnknownName
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

if TYPE_CHECKING:
    from ltl2pddl.app.bench.pddl_learning import SweepOptions

IPC_ORDER = ("blocks", "gripper", "miconic", "visitall-opt11-strips", "logistics00", "depot")
"""The order of the README's table; other domains of an ``ipc`` folder follow by name."""

HEADER = ("| data | learner | plans valid | held-out accuracy | model | transitions | "
          "learn (s) |\n|---|---|---|---|---|---|---|")
IPC_HINT = ("no --ipc DIR given: no IPC domains. To add them, pass --ipc DIR, a folder of "
            "domain folders, each with a domain.pddl and problem files (*.pddl)")
OUTPUT = "learning.md"
TRAINING_PROBLEMS = 3
ROOM_TASKS = 10
"""Sampled Room instructions per learned model whose plans are executed in the world."""


@dataclass(frozen=True)
class LearningOptions(BenchOptions):
    """``seed`` is the first Room seed; the others follow."""

    ipc: Path | None = None
    """Folder of IPC domain folders; ``None``: no IPC domains."""
    domains: tuple[str, ...] | None = None
    """``room``, the tests' PDDL domains and/or domain folders of ``ipc``; ``None``: all."""
    methods: tuple[str, ...] = ("lnn", "intersect")
    """The learners of the Room and IPC rows of ``learning.md``."""
    learners: tuple[str, ...] | None = None
    """The sweep's learners; ``None``: ours (``pddl_learning.OURS``), and the peers with
    ``peers``."""
    peers: bool = False
    seeds: int = 3
    """The sweep's seeds: ``seed``, ``seed + 1``, ..."""
    walks: tuple[int, ...] = (5, 10, 20, 50, 100)
    """The sweep's K."""
    noise: tuple[float, float] | None = None
    """The sweep's noise on the training data: (atoms, failures) rates of ``with_noise``."""
    room_seeds: int = 3
    trajectories: int = 50
    """Room's K."""
    room_tasks: int = ROOM_TASKS
    problems: int | None = None
    """Plan on at most this many problems per IPC domain (``None``: all of them)."""


QUICK = LearningOptions(room_seeds=1, problems=TRAINING_PROBLEMS, room_tasks=5, seeds=1,
                        walks=(5, 20, 50))
"""One Room seed with five instructions, plans only for the problems the IPC rules were
learned on, and the sweep on one seed at K = 5, 20 and 50 (the walks of K = 100 are
most of a sweep's time: with the peers, the quick run stays within 10 minutes)."""


def ipc_domains(ipc: Path) -> list[str]:
    """The domain folders of ``ipc`` (those holding a domain.pddl), in the README's order."""
    try:
        found = sorted(p.name for p in ipc.iterdir() if (p / "domain.pddl").is_file())
    except OSError as exc:
        raise InputError(f"--ipc {ipc}: cannot read the folder ({exc.strerror or exc})"
                         ) from None
    return [d for d in IPC_ORDER if d in found] + [d for d in found if d not in IPC_ORDER]


def _check_ipc(ipc: Path, folders: Sequence[str]) -> None:
    """Before any work: ``ipc`` is a folder of domain folders, and each one used reads as
    PDDL (its domain and the problems the benchmark takes), so that a wrong folder is
    named now, not after Room's rows."""
    from ltl2pddl.app.bench.pddl_learning import ipc_case

    if not folders:
        raise InputError(f"--ipc {ipc}: no domain folders in it; give a folder holding one "
                         f"folder per domain, each with a domain.pddl and problem files, "
                         f"as the IPC benchmark sets are laid out")
    for name in folders:
        try:
            ipc_case(ipc / name)
        except Ltl2pddlError as exc:
            raise InputError(f"--ipc {ipc}: {exc}") from None
        except OSError as exc:
            raise InputError(f"--ipc {ipc}: {ipc / name}: {exc.strerror or exc}") from None


def _plan(options: LearningOptions) -> tuple[bool, list[str], list[str]]:
    """Whether the Room rows are wanted, which IPC folders get a row, and the sweep's
    domains (``pddl_learning``'s names), checked before any work."""
    from ltl2pddl.app.bench.pddl_learning import TEST_DOMAINS

    if options.ipc is not None and not options.ipc.is_dir():
        raise InputError(f"--ipc {options.ipc}: no such directory")
    if options.ipc is not None and system_tree(options.ipc) is not None:
        raise InputError(f"--ipc {options.ipc}: not a folder of PDDL domains")
    # an IPC folder by the sweep's name for it (ipc/<folder>) or by the folder's own
    wanted = ([d.removeprefix("ipc/") for d in options.domains]
              if options.domains is not None else None)
    room = wanted is None or "room" in wanted
    tests = [d for d in TEST_DOMAINS if wanted is None or d in wanted]
    if options.ipc is None:
        ipc = [d for d in wanted or () if d != "room" and d not in TEST_DOMAINS]
        if ipc:
            raise InputError(f"{', '.join(ipc)}: IPC domains need --ipc DIR (a folder of "
                             "domain folders, each with domain.pddl and problem files); the "
                             f"tests' domains are {', '.join(TEST_DOMAINS)}")
        return room, [], tests
    available = ipc_domains(options.ipc)
    if wanted is None:
        _check_ipc(options.ipc, available)
        return room, available, tests + [f"ipc/{d}" for d in available]
    missing = [d for d in wanted if d != "room" and d not in available
               and d not in TEST_DOMAINS]
    if missing:
        raise UnknownName(f"{', '.join(missing)}: not a domain folder of {options.ipc} "
                         f"(it has {', '.join(available) or 'none'}) nor one of the tests' "
                         f"domains ({', '.join(TEST_DOMAINS)})")
    folders = [d for d in wanted if d in available]
    if folders:
        _check_ipc(options.ipc, folders)
    return room, folders, tests + [f"ipc/{d}" for d in folders]


def room_rows(method: str, seeds: Sequence[int], trajectories: int = 50,
              tasks: int = ROOM_TASKS) -> list[str]:
    from learners import learn_model
    from ltl2pddl.app.domains import room_dataset
    from ltl2pddl.data.collect import held_out_seed

    rows = []
    for seed in seeds:
        data = room_dataset(seed, trajectories)
        started = time.perf_counter()
        model = learn_model(data, method=method, seed=seed, progress=False)
        seconds = time.perf_counter() - started
        held = room_dataset(held_out_seed(seed), 10)
        acc = model.accuracy(held.transitions, held.universe)
        valid, solved = room_plans_valid(model, held_out_seed(seed), tasks)
        rows.append(_row(f"room (seed {seed})", method, valid, solved, tasks, acc, model,
                         len(data), seconds))
    return rows


def room_plans_valid(model: LearnedModel, seed: int, tasks: int) -> tuple[int, int]:
    """(valid, solved) of ``tasks`` sampled sequential instructions over ``At(X)``: a plan
    is valid when every operator succeeds in the Room world and the automaton, reading
    the world's labels, accepts."""
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.execution.plan import plan_task
    from ltl2pddl.execution.replay import execute
    from ltl2pddl.ltl import ltl_to_automaton
    from ltl2pddl.ltl.samplers import room_subgoals, sample_tasks
    from skills.room import RoomWorld

    valid = solved = 0
    with RoomWorld() as world:
        atoms = room_subgoals(world.universe.of_type("room"))
        for i, task in enumerate(sample_tasks("sequential", atoms, tasks, seed)):
            automaton = ltl_to_automaton(task.formula)
            product = compile_product(model, world.universe, world.reset(seed=seed + i),
                                      automaton)
            planned = plan_task(model, product, "fast-downward", timeout=60)
            if planned.solved:
                solved += 1
                valid += execute(world, automaton, planned.actions, seed=seed + i).accepted
    return valid, solved


def _row(data: str, method: str, valid: int, solved: int, total: int, accuracy: float,
         model: LearnedModel, transitions: int, seconds: float) -> str:
    literals = sum(len(r.precondition) for r in model.rules)
    unsolved = f" ({total - solved} unsolved)" if solved < total else ""
    return (f"| {data} | {method} | **{valid} of {total}**{unsolved} | {100 * accuracy:.1f}% | "
            f"{len(model.rules)} rules, {literals} literals | {transitions} | {seconds:.1f} |")


def ipc_row(folder: Path, method: str, problems: int | None = None) -> str:
    """Learn from walks on the first three problems of ``folder``, plan on its problems."""
    from learners import learn_model
    from ltl2pddl.core.invariants import without_implied
    from ltl2pddl.engines.solve import solve, validate_plan
    from ltl2pddl.io.pddl_reader import (
        goal_atoms_from_up,
        initial_state_from_up,
        read_pddl_problem,
        universe_from_up,
    )
    from ltl2pddl.io.pddl_writer import model_to_up_problem
    from ltl2pddl.io.plans import plan_to_ground_actions, up_plan_from_ground_actions
    from skills.pddl.world import random_walk_dataset

    files = sorted(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")
    if not files:
        raise InputError(f"{folder} has a domain.pddl but no problem files")
    files = files[:problems] if problems is not None else files
    tasks = [read_pddl_problem(folder / "domain.pddl", p) for p in files]
    train = [random_walk_dataset(p, 20, 100, seed=i)
             for i, p in enumerate(tasks[:TRAINING_PROBLEMS])]
    started = time.perf_counter()
    model = learn_model(train, method=method, progress=False)
    seconds = time.perf_counter() - started
    hits = total = valid = solved = 0
    for problem in tasks:
        held = random_walk_dataset(problem, 5, 100, seed=99)
        hits += round(model.accuracy(held.transitions, held.universe) * len(held))
        total += len(held)
        init = initial_state_from_up(problem)
        # planned as compile_product plans: without what this start makes redundant
        exported = model_to_up_problem(without_implied(model, init), universe_from_up(problem),
                                       init, goal_atoms_from_up(problem))
        result = solve(exported.problem, "fast-downward", timeout=60)
        if result.solved:
            solved += 1
            plan = plan_to_ground_actions(exported, result.plan)
            valid += validate_plan(problem, up_plan_from_ground_actions(problem, plan))[0]
    return _row(folder.name, method, valid, solved, len(tasks), hits / total, model,
                sum(len(d) for d in train), seconds)


def _sweep_options(options: LearningOptions, domains: list[str]) -> SweepOptions:
    """The sweep's options: its learners (``--peers`` adds SAM and macq), seeds from
    ``seed`` on, outputs beside ``learning.md``."""
    from ltl2pddl.app.bench.pddl_learning import OURS, PEERS, Noise, SweepOptions

    learners = list(dict.fromkeys(options.learners if options.learners is not None else OURS))
    learners += [p for p in PEERS if options.peers and p not in learners]
    return SweepOptions(domains=tuple(domains), ipc=options.ipc, walks=options.walks,
                        seeds=tuple(range(options.seed, options.seed + options.seeds)),
                        learners=tuple(learners), out=options.out,
                        noise=None if options.noise is None else Noise(*options.noise))


def run(options: LearningOptions = LearningOptions()) -> int:
    """Print the tables row by row as each finishes: the Room and IPC rows to
    ``out/learning.md``, the sweep to ``out/learning-pddl.{md,csv}``."""
    from ltl2pddl.app.bench.pddl_learning import OUTPUT as SWEEP_OUTPUT
    from ltl2pddl.app.bench.pddl_learning import run_sweep
    from ltl2pddl.engines.solve import quiet_up

    room, ipc, sweep = _plan(options)
    target = options.out / OUTPUT
    targets = ([target] if room or ipc else []) + (
        [options.out / f"{SWEEP_OUTPUT}.md", options.out / f"{SWEEP_OUTPUT}.csv"]
        if sweep else [])
    for path in targets:
        if path.exists() and not options.force:
            raise RefusingToOverwrite(f"{path} already exists; pass --force to replace it")
    if options.ipc is None:
        print(IPC_HINT)
    quiet_up()
    if room or ipc:
        _headline(options, room, ipc, target)
    if sweep:
        run_sweep(_sweep_options(options, sweep))
        print(f"\nwrote {targets[-2]} and {targets[-1]}")
    return 0


def _headline(options: LearningOptions, room: bool, ipc: list[str], target: Path) -> None:
    """The Room and IPC rows, printed and written to ``target``."""
    print(HEADER)
    rows: list[str] = []
    seeds = range(options.seed, options.seed + options.room_seeds)
    for domain in (["room"] if room else []) + ipc:
        for method in options.methods:
            if domain == "room":
                new = room_rows(method, seeds, options.trajectories, options.room_tasks)
            else:
                assert options.ipc is not None
                new = [ipc_row(options.ipc / domain, method, options.problems)]
            for row in new:
                print(row, flush=True)
            rows += new
    atomic_write_text(target, "\n".join([HEADER, *rows]) + "\n", overwrite=options.force)
    print(f"\nwrote {target}")


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench learning`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "learning", "learning time and held-out accuracy on Room "
                "(K=50) and, with --ipc, on random walks of IPC domains: "
                "learning.md; the sweep over K on the tests' PDDL domains (and "
                "the IPC ones), every learner judged from its PDDL domain: "
                "learning-pddl.{md,csv}", _main)
    p.add_argument("--ipc", default=None, metavar="DIR",
                   help="a folder of domain folders, each with domain.pddl and "
                   "problem files (without it: Room and the tests' domains)")
    p.add_argument("--domains", nargs="*", default=None,
                   help="room, the tests' PDDL domains (blocks porter lift transport "
                   "doors) and/or folders of --ipc (default: all)")
    p.add_argument("--methods", nargs="*", choices=("lnn", "intersect"), default=None,
                   help="learners of the Room and IPC rows (default: both)")
    p.add_argument("--learners", nargs="*", default=None,
                   choices=("lnn", "lnn-unsafe", "intersect", "sam", "macq"),
                   help="learners of the sweep (default: lnn lnn-unsafe intersect)")
    p.add_argument("--peers", action="store_true",
                   help="the sweep also runs the peers sam and macq (in their venv)")
    p.add_argument("--seeds", type=arguments.int_range(1, 1000), default=None,
                   help="the sweep's seeds --seed, --seed+1, ... (default 3, quick 1)")
    p.add_argument("--walks", type=arguments.int_list(1, 100_000), default=None,
                   metavar="K,K,...",
                   help="the sweep's K, walks per training problem (default "
                   "5,10,20,50,100; quick 5,20,50)")
    p.add_argument("--noise", type=_noise_rates, default=None,
                   metavar="atoms=R,failures=R",
                   help="corrupt the sweep's training data: each observed atom "
                   "flipped with probability R (atoms), successes recorded as "
                   "failed (failures); e.g. atoms=0.01 or failures=0.05")
    p.add_argument("--room-seeds", type=arguments.int_range(1, 1000), default=None,
                   help="Room runs, seeds --seed, --seed+1, ... (default 3, quick 1)")
    p.add_argument("--trajectories", type=COUNT, default=None,
                   help="Room's K (default 50)")
    p.add_argument("--room-tasks", type=arguments.int_range(1, 1000), default=None,
                   help="Room instructions planned and executed per learned model "
                   "(default 10, quick 5)")


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, LearningOptions(), QUICK))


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
