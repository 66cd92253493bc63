"""The ``ltl2pddl`` command line.

Heavy packages (torch, the environments) are imported inside the commands that
need them, so ``ltl2pddl --help`` and ``import ltl2pddl`` stay fast.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import json
import os
import re
import signal
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from ltl2pddl.app import adaptation, arguments, pddl_commands, reports, run_output
from ltl2pddl.app.interrupts import interrupted, signals_as_exceptions
from ltl2pddl.backends.base import JobsFailed
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError, Ltl2pddlError, TimeUp
from ltl2pddl.io.files import (
    OutputNotWritten,
    RefusingToOverwrite,
    atomic_write_text,
    file_set,
)

if TYPE_CHECKING:
    from unified_planning.plans import SequentialPlan

    from ltl2pddl.app.bench.planners import Instance as PlannerInstance
    from ltl2pddl.app.bench.planners import Record as PlannerRecord
    from ltl2pddl.app.domains import DomainSpec
    from ltl2pddl.compile.product import ProductProblem
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.symbols import GroundAction
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.data.dataset import Dataset
    from ltl2pddl.execution.plan import PlannedTask
    from ltl2pddl.ltl import Automaton
    from ltl2pddl.ltl.formula import Formula
    from skills.recording import FrameRecorder

COUNT = arguments.int_range(1, 100_000)
"""Trajectories, steps, tasks, trials: at least one (0 used to mean the default, or an
empty result), at most 100000 (a typo of 10**9 would otherwise run for days)."""
WORKERS = arguments.int_range(1, 256)
TRAIN_MIN_STEPS = 2_000
"""SAC starts learning after 1000 steps (``skills.blocks.reach``); fewer saved an
untrained policy."""

LEARN_OUTPUTS = ("dataset.jsonl", "model.json", "domain.pddl", "problem.pddl", "rules.txt")


_refuse_existing = arguments.refuse_existing


def _world_factory(spec: DomainSpec, args: argparse.Namespace, disturbance: float = 0.0
                   ) -> Callable[[], SymbolicWorld]:
    """A picklable world factory (parallel collection builds one world per process).
    ``disturbance`` is for execution only: data are never collected with it."""
    skills: dict[str, Any] = {}
    if spec.controllers or getattr(args, "controller", None) is not None:
        skills.update(controller=_controller_choice(spec, args),
                      policy=getattr(args, "policy", None))
    if spec.simulated:
        skills["disturbance"] = disturbance
    elif disturbance:
        raise InputError(f"--disturb applies to simulated worlds; {spec.name} has none")
    return functools.partial(spec.make_world, args.layout, **skills)


def _controller_choice(spec: DomainSpec, args: argparse.Namespace) -> str:
    """``--controller``, or the domain's default (its learned skills), if the domain has
    it; a name of another domain's controllers is refused rather than ignored."""
    from ltl2pddl.app.domains import DOMAINS

    choice: str | None = getattr(args, "controller", None)
    if not spec.controllers:
        raise InputError(f"--controller {choice}: {spec.name}'s operators act on the symbols; "
                         "no controller executes them (it applies to "
                         f"{', '.join(n for n, d in DOMAINS.items() if d.controllers)})")
    if choice is None:
        return spec.controllers[0]
    if choice not in spec.controllers:
        raise InputError(f"--controller {choice}: {spec.name}'s operators are executed by "
                         f"{' or '.join(spec.controllers)}")
    return choice


def _collect(spec: DomainSpec, args: argparse.Namespace,
             make_world: Callable[[], SymbolicWorld], world: SymbolicWorld) -> Dataset:
    """The paper's random exploration; simulated worlds in parallel processes."""
    from ltl2pddl.data.collect import collect_dataset, collect_parallel

    trajectories = args.trajectories or spec.default_trajectories
    workers = args.workers or (min(2, os.cpu_count() or 1) if spec.simulated else 1)
    skills = (f", {_controller_choice(spec, args)} controller" if spec.controllers else "")
    where = getattr(args, "backend", "local")
    print(f"collecting {trajectories} random trajectories of at most {args.max_steps} operators "
          f"in {spec.name} (seed {args.seed}{skills}"
          + (", on Ray)" if where == "ray" else
             f", {workers} worker processes)" if workers > 1 else ")"))
    if spec.simulated or workers > 1 or where != "local":
        from ltl2pddl.backends import backend

        return collect_parallel(
            make_world, trajectories, args.max_steps, seed=args.seed,
            local_probability=args.local_probability, workers=workers,
            progress=not args.quiet, backend=backend(where, workers))
    return collect_dataset(world, trajectories, args.max_steps, seed=args.seed,
                           local_probability=args.local_probability, progress=not args.quiet)


def _learn(args: argparse.Namespace) -> int:
    from learners import learn_model
    from ltl2pddl.app.domains import domain
    from ltl2pddl.io.atoms import parse_atoms
    from ltl2pddl.io.pddl_writer import model_to_up_problem, write_pddl

    if getattr(args, "traces", None) is not None or getattr(args, "pddl", None) is not None:
        from ltl2pddl.app.learn_inputs import learn_from_inputs

        return learn_from_inputs(args)
    args.domain = args.domain or "room"  # None when not given, so that --traces can refuse it
    spec = domain(args.domain)
    out = arguments.output_dir(args.out, "--out")
    _refuse_existing(out, LEARN_OUTPUTS, args.force)
    make_world = _world_factory(spec, args)
    world = make_world()
    init = world.reset(seed=args.seed)
    if args.goal is not None and not args.goal.strip():
        raise InputError("--goal is empty; give atoms such as 'Visited(r7) & HasKey(red)', or "
                         "leave --goal out for the domain's default goal")
    goal = parse_atoms(args.goal, world.universe) if args.goal else spec.default_goal(init)
    dataset = _collect(spec, args, make_world, world)
    failed = sum(not t.changed for t in dataset.transitions)
    print(f"  {len(dataset)} transitions, {failed} of them failed operators")
    model = learn_model(
        dataset, method=args.method, seed=args.seed, epochs=args.epochs,
        conjunctions=args.conjunctions, safe=not args.unsafe, progress=not args.quiet,
    )
    model.metadata["world"] = {"domain": args.domain, "layout": args.layout, "seed": args.seed}
    rules = model.format_rules()
    print(f"\nlearned {len(model.rules)} rules in {model.metadata['learning_seconds']:.1f} s "
          f"({args.method}):")
    print("  " + rules.replace("\n", "\n  "))
    noise = reports.noise_line(model.metadata)
    if noise:
        print(noise)
    for warning in reports.rule_warnings(model):
        print(warning, file=sys.stderr)

    exported = model_to_up_problem(model, world.universe, init, goal, name=f"{args.domain}-task")
    with file_set(out, LEARN_OUTPUTS, overwrite=args.force) as stage:  # all five, or none
        dataset.save(stage / "dataset.jsonl")
        model.save(stage / "model.json")
        write_pddl(exported, stage / "domain.pddl", stage / "problem.pddl")
        atomic_write_text(stage / "rules.txt", rules + "\n")
    print(f"\ngoal of problem.pddl: {' & '.join(str(a) for a in goal)}")
    print(f"wrote {', '.join(LEARN_OUTPUTS)} to {out}/")
    return 0


SOLVE_OUTPUTS = ("domain.pddl", "problem.pddl", "plan.txt")


def _check_vocabulary(model: LearnedModel, world: SymbolicWorld, path: str | Path,
                      world_name: str) -> None:
    """A model is only meaningful in a world with its predicates and operators."""
    sig, wsig = model.signature, world.universe.signature
    if (sig.predicates, sig.operators) != (wsig.predicates, wsig.operators):
        raise InputError(
            f"{path} was learned over another vocabulary than the {world_name} world "
            f"(predicates {[p.name for p in sig.predicates]})"
        )


def _instruction(args: argparse.Namespace, world: SymbolicWorld,
                 seconds: float | None = None) -> tuple[Formula, Any]:
    """The user's formula, checked against the world's atoms, and its automaton (Spot's
    translation given ``seconds`` at most)."""
    from ltl2pddl.ltl import parse_formula
    from ltl2pddl.ltl.conjunction import instruction_automaton

    formula = parse_formula(args.formula, world.universe, semantics=args.semantics)
    return formula, instruction_automaton(formula, args.semantics, args.encoding, seconds)


_state_name = reports.state_name
_automaton_line = reports.automaton_line


def _warn_order(formula: Formula, model: LearnedModel) -> None:
    """Once, on stderr: the formula seems to order atoms that never become false (Visited)."""
    from ltl2pddl.ltl.monotone import monotone_order_warnings

    for message in monotone_order_warnings(formula, model):
        print(f"warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def _model_in_world(args: argparse.Namespace
                    ) -> Iterator[tuple[LearnedModel, str, SymbolicWorld]]:
    """``--model`` loaded, with the world it was learned in (``--domain`` and ``--layout``,
    by default the model's own), whose vocabulary it must have; the world closed after."""
    from ltl2pddl.app.domains import domain
    from ltl2pddl.core.model import LearnedModel

    model = LearnedModel.load(arguments.input_file(args.model, "--model"))
    origin = _world_of(model, args.model)
    domain_name = args.domain or origin.get("domain") or "room"
    spec = domain(domain_name)
    args.layout = args.layout or origin.get("layout")
    with contextlib.closing(_world_factory(spec, args)()) as world:
        _check_vocabulary(model, world, args.model, domain_name)
        if not model.rules:
            for warning in reports.rule_warnings(model):
                print(f"{warning} ({args.model})", file=sys.stderr)
        yield model, domain_name, world


def _model_files(args: argparse.Namespace) -> tuple[str, str, str]:
    """``--model`` for ``compile`` and ``map-plan``'s route: the learned model exported as
    PDDL in its world's start state (``--domain``, ``--layout``, ``--seed``), as ``solve``
    plans on it."""
    from ltl2pddl.io.pddl_writer import model_to_up_problem

    with _model_in_world(args) as (model, domain_name, world):
        exported = model_to_up_problem(model, world.universe, world.reset(seed=args.seed),
                                       None, name=f"{domain_name}-task")
    return exported.domain_pddl, exported.problem_pddl, f"{args.model} in {domain_name}"


def _solve(args: argparse.Namespace) -> int:
    """Plan for an instruction on a learned model: compile the product, solve, check both
    ways, print the plan with the automaton's states, optionally execute it. With
    ``--pddl``, on the user's own PDDL problem (``pddl_commands.solve_pddl``)."""
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.engines.status import PlanStatus
    from ltl2pddl.execution.plan import plan_task

    if args.pddl:
        for option in ("execute", "domain", "layout"):
            if getattr(args, option):
                raise InputError(f"--{option} applies to a learned model (--model); a PDDL "
                                 f"problem has its own start state and no world to execute in")
        return pddl_commands.solve_pddl(args, _model_files)
    if args.formula is None:
        raise InputError("--formula is required with --model")
    if args.no_goal:
        raise InputError("--no-goal applies to --pddl: a learned model's task has no goal "
                         "but the formula")
    registry.require(args.planner)  # a missing engine is reported before any work
    out = arguments.output_dir(args.out, "--out") if args.out else None
    if out is not None:
        _refuse_existing(out, SOLVE_OUTPUTS, args.force)
    with _model_in_world(args) as (model, domain_name, world):
        init = world.reset(seed=args.seed)
        # --timeout bounds the whole task: Spot's translation, the product's compilation
        # and the planner each get what is left of it.
        started = time.monotonic()
        deadline = started + args.timeout
        try:
            formula, automaton = _instruction(args, world, seconds=args.timeout)
            if time.monotonic() > deadline:  # Spot kept to it; our minimisation may not have
                raise TimeUp(_late_automaton(automaton))
            product = compile_product(model, world.universe, init, automaton,
                                      name=f"{domain_name}-ltl", deadline=deadline)
        except TimeUp as stop:
            print(f"{args.planner}: timeout after {time.monotonic() - started:.1f} s ({stop})")
            return 3
        print(f"formula ({args.semantics}): {formula}")
        _warn_order(formula, model)
        print(f"{_automaton_line(automaton)}, product adds {product.sync_actions} sync "
              f"actions")
        left = deadline - time.monotonic()
        if left <= 0:
            print(reports.no_time_to_plan(args.planner, started, args.timeout))
            if out is not None:
                _write_product(product, formula, out, args.force, None)
            return 3
        task = plan_task(model, product, args.planner, timeout=left)
        if not task.solved:
            print(f"{args.planner}: {task.status} after {task.seconds:.1f} s ({task.message})")
            if out is not None:
                _write_product(product, formula, out, args.force, None)
            # 1: the task has no plan; 3: the engine failed or ran out of time or memory
            return 1 if task.status is PlanStatus.UNSOLVABLE else 3
        _print_plan(task, automaton)
        if out is not None:
            _write_product(product, formula, out, args.force,
                           task.result.plan if task.result is not None else None)
        if args.execute:
            return _execute_plan(world, automaton, task.actions, args.seed, domain_name)
    return 0


def _compile_command(args: argparse.Namespace) -> int:
    return pddl_commands.compile_command(args, _model_files)


def _late_automaton(automaton: Automaton) -> str:
    """Why the time was up after the automaton was built."""
    from ltl2pddl.compile.timeouts import size_advice

    states = len(automaton.states)
    return f"the time was up while building the automaton ({states} states)" \
        f"{size_advice(states)}"


def _write_product(product: ProductProblem, formula: Formula, out: Path, force: bool,
                   plan: SequentialPlan | None) -> None:
    """The product's PDDL and, if there is one, its plan, as one set (``file_set``),
    written once the planner has answered: a full disk costs the files, not the answer,
    which is printed already."""
    from ltl2pddl.io.pddl_writer import write_pddl
    from ltl2pddl.io.plans import plan_to_pddl_text

    names = SOLVE_OUTPUTS if plan is not None else SOLVE_OUTPUTS[:2]
    with file_set(out, names, overwrite=force) as stage:
        write_pddl(product.exported, stage / "domain.pddl", stage / "problem.pddl",
                   comment=f"ltl2pddl product for: {formula}")
        if plan is not None:
            atomic_write_text(stage / "plan.txt", plan_to_pddl_text(product.exported, plan))
    if plan is None:  # no old plan beside the new PDDL
        _remove_owned(out, [out / "plan.txt"])
    print(f"product PDDL written to {out}/domain.pddl and {out}/problem.pddl")
    if plan is not None:
        print(f"plan written to {out}/plan.txt (a plan of domain.pddl and problem.pddl)")


def _print_plan(task: PlannedTask, automaton: Automaton) -> None:
    """The checked plan, one operator a line, with the automaton state after it."""
    assert task.replay is not None  # a solved task has been replayed
    states = task.replay.automaton_states
    print(f"{task.planner}: plan of {len(task.actions)} operators in {task.seconds:.1f} s, "
          f"validated by UP's PlanValidator and by replay through the automaton")
    print(f"   {'start':<20} automaton {_state_name(automaton, states[0])}")
    for step, (action, q) in enumerate(zip(task.actions, states[1:], strict=True), 1):
        accept = "  (accepting)" if q in automaton.accepting else ""
        print(f"{step:3d}. {str(action):<20} automaton {_state_name(automaton, q)}{accept}")


def _execute_plan(world: SymbolicWorld, automaton: Automaton,
                  plan: tuple[GroundAction, ...], seed: int, domain_name: str) -> int:
    """Run the plan in the world; the formula is judged on the labels the world produces."""
    from ltl2pddl.execution.replay import execute

    run = execute(world, automaton, plan, seed=seed)
    verdict = "satisfied" if run.accepted else f"NOT satisfied ({run.failure})"
    print(f"executed in the {domain_name} world: formula {verdict} on the observed labels")
    return 0 if run.accepted else 1


RUN_DEFAULT_MODEL = "out/{domain}/model.json"

CRITIC_NAMES = {"blocks-pybullet": "the reaching policy's critic",
                "reacher": "the reaching policy's critic (control steps)",
                "room": "the Room controller's Q-values (expected steps)"}
"""What prices operators under ``--costs critic``, as ``run`` reports it."""


def _run(args: argparse.Namespace) -> int:
    """Follow an instruction in the domain's (simulated) world, end to end: load or learn
    the model, then plan, execute, watch and replan (``follow``), filming if asked."""
    from ltl2pddl.app.domains import domain
    from ltl2pddl.execution.follow import follow

    if args.pddl is not None:
        from ltl2pddl.app.run_pddl import run_pddl

        return run_pddl(args)
    spec = domain(args.domain or "blocks")
    if spec.executes_in is not None:
        spec = domain(spec.executes_in)
    args.planner = args.planner or spec.planner
    registry.require(args.planner)  # a missing engine is reported before any work
    gif = arguments.output_file(args.gif, "--gif") if args.gif else None
    frames = arguments.output_dir(args.frames, "--frames") if args.frames else None
    _refuse_recordings(gif, frames, args.force)
    model_path = _check_run_model(spec, args)
    adaptation.check_outputs(args, model_path)
    _costs_choice(spec, args)  # a conflict with --planner is refused before any learning
    make_world = _world_factory(spec, args)
    with contextlib.closing(_world_factory(spec, args, args.disturb)()) as world:
        formula, automaton = _instruction(args, world)
        model = _run_model(spec, args, make_world, world)
        adapt = adaptation.relearner(args, model_path, model)
        print(f"formula ({args.semantics}): {formula}")
        _warn_order(formula, model)
        if getattr(automaton, "components", None) is None:
            print(f"automaton: {len(automaton.states)} states, accepting "
                  f"{', '.join(f'q{q}' for q in sorted(automaton.accepting))}")
        else:
            print(f"{_automaton_line(automaton)}, accepting when every one accepts")
        recorder = _recorder(world, spec, gif, frames)
        if recorder is not None:
            recorder.caption = f"{formula}"
        costs = _edge_costs(spec, args, world)
        print("edge costs: " + (f"{CRITIC_NAMES.get(spec.name, 'the skills')}, recomputed at "
                                "every (re)plan" if costs is not None else "unit (plan length)"))
        result = follow(world, model, automaton, args.planner, seed=args.seed,
                        timeout=args.timeout, max_replans=args.max_replans,
                        observer=run_output.observer(args.planner, automaton, recorder),
                        costs=costs, adapt=adapt)
        code = run_output.finish(result, model_path, args.force)
        if recorder is not None:
            _write_recording(recorder, world, result.accepted, gif, frames, args.force)
    return code


def _refuse_recordings(gif: Path | None, frames: Path | None, force: bool) -> None:
    """Before any work: a run's film never replaces another without --force."""
    if gif is not None and gif.exists() and not force:
        raise RefusingToOverwrite(f"{gif} already exists; pass --force to replace it")
    if frames is not None and frames.exists() and any(frames.glob("frame_*.png")) \
            and not force:
        raise RefusingToOverwrite(f"{frames} already holds frames; pass --force to replace them")


def _run_model(spec: DomainSpec, args: argparse.Namespace,
               make_world: Callable[[], SymbolicWorld], world: SymbolicWorld) -> LearnedModel:
    """The model at --model (or the domain's default path), learned and saved there first
    if it does not exist yet."""
    from learners import learn_model
    from ltl2pddl.app.adaptation import DATA_NAME
    from ltl2pddl.core.model import LearnedModel

    model_path = Path(args.model or RUN_DEFAULT_MODEL.format(domain=spec.name))
    if model_path.exists():
        model = LearnedModel.load(model_path)
        _check_vocabulary(model, world, model_path, spec.name)
        print(f"model: {model_path} ({len(model.rules)} rules)")
        return model
    print(f"no model at {model_path}: learning one in {spec.name} first"
          + (" (K=100 takes about 15 min on 2 cores; --trajectories 10 already gives "
             "the blocks rules)" if spec.simulated and not args.trajectories else ""))
    dataset = _collect(spec, args, make_world, world)
    model = learn_model(dataset, seed=args.seed, progress=not args.quiet)
    model.metadata["world"] = {"domain": spec.name, "layout": args.layout, "seed": args.seed}
    with file_set(model_path.parent, (model_path.name, DATA_NAME),
                  overwrite=args.force) as stage:  # the model with its data, for --adapt
        model.save(stage / model_path.name)
        dataset.save(stage / DATA_NAME)
    print(f"learned {len(model.rules)} rules in "
          f"{model.metadata['learning_seconds']:.1f} s, saved to {model_path} (its data: "
          f"{model_path.parent / DATA_NAME}):")
    print("  " + model.format_rules().replace("\n", "\n  "))
    for warning in reports.rule_warnings(model):
        print(warning, file=sys.stderr)
    return model


def _recorder(world: SymbolicWorld, spec: DomainSpec, gif: Path | None,
              frames: Path | None) -> FrameRecorder | None:
    """A recorder plugged into the world when --gif or --frames asks for a film."""
    from ltl2pddl.core.world import RenderedWorld

    if gif is None and frames is None:
        return None
    from skills.recording import FrameRecorder

    if not isinstance(world, RenderedWorld):
        raise InputError(f"the {spec.name} world does not render; drop --gif/--frames")
    recorder = FrameRecorder()
    world.recorder = recorder
    return recorder


def _write_recording(recorder: FrameRecorder, world: SymbolicWorld, accepted: bool,
                     gif: Path | None, frames: Path | None, force: bool) -> None:
    """The last frame with the verdict, then the PNG frames and/or the GIF."""
    from ltl2pddl.core.world import RenderedWorld

    recorder.caption = "done: satisfied" if accepted else "stopped: not satisfied"
    if isinstance(world, RenderedWorld):
        recorder.add(world.render())
    if frames is not None:
        if force:  # 75 old frames must not stay beside 2 new ones
            _remove_owned(frames, [f for f in frames.glob("frame_*.png")
                                   if FRAME_NAME.fullmatch(f.name)])
        paths = recorder.write_pngs(frames, overwrite=force)
        print(f"wrote {len(paths)} frames to {frames}/")
    if gif is not None:
        recorder.write_gif(gif, overwrite=force)
        print(f"wrote {gif} ({len(recorder.frames)} frames)")


FRAME_NAME = re.compile(r"frame_\d{4,}\.png")
"""The names ``FrameRecorder.write_pngs`` gives; only these are removed by --force."""


def _remove_owned(folder: Path, files: list[Path]) -> None:
    """``--force`` replaces a whole output set: remove the files of the previous one that
    this command writes (and no other file in ``folder``) before writing the new set."""
    for path in files:
        try:
            path.unlink(missing_ok=True)
        except OSError as exc:
            raise InputError(f"cannot replace {path} in {folder}: {exc.strerror or exc}"
                             ) from None


def _world_of(model: LearnedModel, path: str) -> dict[str, str]:
    """The world a model was learned in (``metadata.world``: domain and layout names), which
    ``solve`` uses when no --domain or --layout is given; checked, since a user may edit it."""
    world = model.metadata.get("world", {})
    if not isinstance(world, dict):
        raise InputError(f"{path}: metadata.world must be an object, got {type(world).__name__}")
    for key in ("domain", "layout"):
        value = world.get(key)
        if value is not None and not isinstance(value, str):
            raise InputError(f"{path}: metadata.world.{key} must be a name (a string), got "
                             f"{json.dumps(value)}")
    return {k: v for k, v in world.items() if k in ("domain", "layout") and v is not None}


TRAIN_DEFAULTS = {"blocks": ("out/skills/reach_sac.json", 40_000, 20),
                  "room": ("out/skills/room_dqn.json", 600_000, 1000),
                  "reacher": ("out/skills/reacher_sac.json", 60_000, 200)}
"""Per ``train-skill --domain``: where the policy goes, training steps, evaluation trials."""
ROOM_TRAIN_MIN_STEPS = 10_000
"""DQN starts learning after 5000 steps (``skills.room.training``)."""


def _train_skill(args: argparse.Namespace) -> int:
    """Retrain the domain's skill policy and report how well it, and the skills built on
    it, do."""
    default_out, default_steps, default_trials = TRAIN_DEFAULTS[args.domain]
    out = arguments.output_file(args.out or default_out, "--out")
    args.steps = args.steps or default_steps
    args.skill_trials = default_trials if args.skill_trials is None else args.skill_trials
    if args.domain == "room" and args.steps < ROOM_TRAIN_MIN_STEPS:
        raise InputError(f"--steps {args.steps}: the Room DQN needs at least "
                         f"{ROOM_TRAIN_MIN_STEPS} (it starts learning after 5000)")
    if args.domain == "reacher" and args.skill_trials < 4:
        raise InputError(f"--skill-trials {args.skill_trials}: the Reacher's policy is always "
                         "measured (it takes seconds), on at least 4 reaches and 1 chain")
    from skills.common.policy_files import check_target

    check_target(out, args.force)  # before minutes of training, not after
    if args.domain == "room":
        return _train_room_skill(args, out)
    if args.domain == "reacher":
        return _train_reacher_skill(args, out)
    from skills.blocks.reach import THRESHOLD, train_reach_policy  # PyBullet: after the checks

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


def _train_room_skill(args: argparse.Namespace, out: Path) -> int:
    """Train the Room controller's DQN, measure it on real layouts, then save it: exit 1
    (saved all the same, to be looked at) if it misses the acceptance figures."""
    import time

    from skills.room.evaluation import evaluate_controller
    from skills.room.learned import LearnedRoomController
    from skills.room.policy_file import save_room_policy
    from skills.room.training import NET_ARCH, train_room_controller

    print(f"training DQN ({'x'.join(map(str, NET_ARCH))} MLP) to leave a room towards a "
          f"neighbour, {args.steps} steps (seed {args.seed})")
    start = time.perf_counter()
    model = train_room_controller(args.steps, seed=args.seed, progress=not args.quiet)
    seconds = time.perf_counter() - start
    print(f"trained in {seconds:.0f} s")
    figures: dict[str, float | int | str] = {"steps": args.steps, "seed": args.seed,
                                             "training_seconds": round(seconds, 1)}
    report = None
    if args.skill_trials:
        report = evaluate_controller(LearnedRoomController(model), args.skill_trials,
                                     args.skill_trials, seed=args.seed,
                                     progress=not args.quiet)
        print(f"on {args.skill_trials} passable and {args.skill_trials} blocked trials in "
              "random layouts:\n  " + report.summary().replace("\n", "\n  "))
        figures.update(success_rate=round(report.success_rate, 4),
                       step_ratio=round(report.step_ratio, 4),
                       false_successes=report.false_successes)
    path = save_room_policy(model, out, overwrite=args.force, **figures)
    print(f"saved to {path}; use it with: ltl2pddl run --domain room --policy {path} ...")
    if report is not None and not report.acceptable():
        print("below the acceptance figures (99% success, step ratio 1.1, no false success): "
              "train longer (--steps) or with another --seed", file=sys.stderr)
        return 1
    return 0


def _train_reacher_skill(args: argparse.Namespace, out: Path) -> int:
    """Train the Reacher's reaching policy, measure single reaches and chains of five as
    ``bench skills --domain reacher`` does, then save it with the figures: exit 1 (saved
    all the same, to be looked at) if it misses the marks."""
    from skills.reacher.evaluation import CHAIN_MARK, REACH_MARK, describe
    from skills.reacher.training import NET_ARCH, retrain_reacher_policy

    reaches, chains = args.skill_trials, args.skill_trials // 4
    print(f"training SAC + HER ({'x'.join(map(str, NET_ARCH))} MLP) to stop the fingertip at "
          f"a ball, {args.steps} steps (seed {args.seed}); then {reaches} reaches and "
          f"{chains} chains of five")
    report = retrain_reacher_policy(out, args.steps, seed=args.seed, overwrite=args.force,
                                    progress=not args.quiet, reach_count=reaches,
                                    chain_count=chains)
    print(f"trained in {report.seconds:.0f} s")
    for figures in (report.reaches, report.chains):
        print("  " + describe(figures).replace("\n", "\n  "))
    print(f"saved to {report.path}; use it with: ltl2pddl run --domain reacher --policy "
          f"{report.path} ...")
    if not report.passed:
        print(f"below the marks ({100 * REACH_MARK:.0f}% of reaches, {100 * CHAIN_MARK:.0f}% "
              "of chains): train longer (--steps) or with another --seed", file=sys.stderr)
        return 1
    return 0


def _edge_costs(spec: DomainSpec, args: argparse.Namespace, world: SymbolicWorld
                ) -> Callable[[], Callable[[GroundAction], float]] | None:
    """``--costs critic`` or unit costs. Critic costs are the default where the domain's
    skills price operators (``DomainSpec.costs``) and the planner takes action costs (as
    its UP engine class says, see ``registry.takes_action_costs``)."""

    if _costs_choice(spec, args) == "unit" or spec.costs is None:
        return None
    return spec.costs(world, args.policy)


def _costs_choice(spec: DomainSpec, args: argparse.Namespace) -> str:
    """``critic`` or ``unit``, refusing a choice the world or the planner cannot honour;
    ``run`` asks before learning, so a conflict costs nothing."""
    takes_costs = registry.takes_action_costs(args.planner)
    choice: str = args.costs or (
        "critic" if spec.costs is not None and takes_costs else "unit")
    if choice == "unit":
        return choice
    if spec.costs is None:
        raise InputError(f"--costs critic needs a world executed by the learned skills; "
                         f"{spec.name} has none (use --costs unit)")
    if not takes_costs:
        raise InputError(f"{args.planner} cannot minimise action costs; pass --costs unit or "
                         f"use {', '.join(registry.cost_engines())}")
    return choice


def _check_run_model(spec: DomainSpec, args: argparse.Namespace) -> Path:
    """``run --model``: a readable file, or a place where the learned one can be saved
    with its data (checked before learning it, not after); the model's path."""
    from ltl2pddl.app.adaptation import DATA_NAME

    path = Path(args.model or RUN_DEFAULT_MODEL.format(domain=spec.name))
    if path.exists():
        arguments.input_file(path, "--model")
        return path
    arguments.output_file(path, "--model")
    data = path.parent / DATA_NAME
    if data.exists() and not args.force:
        raise RefusingToOverwrite(
            f"{data} exists but {path} does not: run would learn a model and save its "
            f"training data there; pass --force to replace it, or --model elsewhere")
    return path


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


BENCH_TIMEOUT, QUICK_TIMEOUT = 60.0, 20.0
"""Seconds per planner call in the planner and route comparisons; a quick run is a
check that everything runs, not a measurement, so it gives up sooner."""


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
    _refuse_existing(out, names, args.force)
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
    _refuse_existing(out, ("routes.md",), args.force)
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
    _refuse_existing(out, ("overhead.md",), args.force)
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
    _refuse_existing(out, ("conjunctions.md",), args.force)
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
    _refuse_existing(out, names, args.force)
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


TRUST_POLICY_HELP = ("load an SB3 .zip as --policy. Such zips keep their settings as Python "
                     "pickles, which can run any code when loaded: pass this only for a file "
                     "you trust. It is converted once to the safe .json + .pt format "
                     "(train-skill writes that format)")


def _bench_parser(sub: Any) -> None:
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
    from ltl2pddl.app.bench import adapt

    adapt.add_parser(what, _bench_command)


def _bench_command(what: Any, name: str, help: str, func: Callable[[argparse.Namespace], int],
                   out: str = BENCH_OUT) -> argparse.ArgumentParser:
    """One benchmark's parser, with the options every benchmark takes."""
    p: argparse.ArgumentParser = what.add_parser(name, help=help, description=help)
    p.add_argument("--quick", action="store_true",
                   help="a small, fast variant (a couple of minutes)")
    p.add_argument("--out", default=None, help=f"directory for the outputs (default: {out})")
    p.add_argument("--seed", type=arguments.seed, default=0)
    p.add_argument("--force", action="store_true", help="replace existing outputs")
    p.set_defaults(func=func)
    return p


def _encoding_argument(parser: argparse.ArgumentParser) -> None:
    from ltl2pddl.ltl.conjunction import ENCODINGS

    parser.add_argument("--encoding", choices=ENCODINGS, default="auto",
                        help="how the instruction goes into the product: one minimal automaton "
                        "(single, Spot's), one per top-level conjunct run side by side "
                        "(parallel), or the formula's alternating automaton (linear: size "
                        "linear in the formula, no Spot; co-safe formulas by their syntax, or "
                        "LTLf; a formula of F, &, | and literals gets one witness action per "
                        "eventuality, no per-step bookkeeping); auto (default) takes linear "
                        "for such formulas from 5 atoms and for any formula of more than 10, "
                        "parallel for conjunctions (a problem's PDDL3 constraints too) once "
                        "one automaton could reach 32 states, single otherwise")


def _quiet_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _engines_argument(parser: argparse.ArgumentParser, help: str | None = None) -> None:
    parser.add_argument("--engines", nargs="*", default=None, help=help)


def _bench_timeout_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--timeout`` of a planner benchmark (``None``: the full or quick default)."""
    parser.add_argument("--timeout", type=arguments.positive_seconds, default=None,
                        help=f"{what} (default {BENCH_TIMEOUT:g}, quick {QUICK_TIMEOUT:g})")


def _planner_limits(parser: argparse.ArgumentParser) -> None:
    """The planner comparisons' limits per call (``None``: the full or quick default)."""
    _bench_timeout_argument(parser, "seconds per planner call")
    parser.add_argument("--memory-mb", type=arguments.int_range(64, 1 << 20), default=4096,
                        help="memory per planner call, 64..1048576 MB")


def _add_bench_planners(what: Any) -> None:
    planners = _bench_command(what, "planners", "every engine on growing Room, blocks and "
                              "formula instances: planners.{csv,md,png}", _bench_planners)
    _engines_argument(planners, "default: all of " + ", ".join(registry.names()))
    _planner_limits(planners)
    planners.add_argument("--workers", type=WORKERS, default=1,
                          help="planner calls at a time (default 1: no two calls share "
                          "the machine, so their times compare)")
    _backend_argument(planners)


def _add_bench_routes(what: Any) -> None:
    routes = _bench_command(what, "routes", "our product against UP's PDDL3 trajectory "
                            "constraints: routes.md", _bench_routes)
    _engines_argument(routes, "the first is used (default: fast-downward-opt)")
    _planner_limits(routes)


def _add_bench_overhead(what: Any) -> None:
    overhead = _bench_command(what, "overhead", "what a planner call costs besides planning: "
                              "solve against the engine called in-process through UP, on "
                              "Room products of growing size: overhead.md", _bench_overhead)
    _engines_argument(overhead, "default: every installed one of " + ", ".join(registry.names()))
    overhead.add_argument("--repeat", type=arguments.int_range(1, 100), default=None,
                          help="calls each way per cell (default 5, quick 2)")
    _bench_timeout_argument(overhead, "seconds per planner call")


def _add_bench_conjunctions(what: Any) -> None:
    conj = _bench_command(what, "conjunctions", "instructions whose automaton explodes (n "
                          "eventualities: 2^n states), with one automaton and with one per "
                          "conjunct side by side: conjunctions.md", _bench_conjunctions)
    conj.add_argument("--planner", default="fast-downward", help="default: %(default)s")
    _bench_timeout_argument(conj, "seconds per task, translation and compilation included")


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
    _bench_timeout_argument(p, "seconds per compilation and per planner call")


def _bench_formulas(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import formulas
    from ltl2pddl.app.bench.plan4past_peer import ensure_venv

    out = arguments.output_dir(args.out or BENCH_OUT, "--out")
    domains = args.domains or (("room",) if args.quick else formulas.DOMAINS)
    names = ("formulas.md", "formulas.csv", *(f"formulas_{d}.png" for d in domains))
    _refuse_existing(out, names, args.force)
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
    _bench_timeout_argument(goals, "seconds per compilation and per planner call")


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
    _backend_argument(skills)
    skills.add_argument("--trust-policy", action="store_true", help=TRUST_POLICY_HELP)
    _quiet_argument(skills)


def _add_bench_blocks_learning(what: Any) -> None:
    blearn = _bench_command(what, "blocks-learning", "the paper's blocks learning in PyBullet "
                            "(K=100, quick 6): model.json, dataset.jsonl", _bench_blocks_learning,
                            out="out/blocks-pybullet")
    blearn.add_argument("--trajectories", type=COUNT, default=None)
    blearn.add_argument("--max-steps", type=COUNT, default=None)
    blearn.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    blearn.add_argument("--controller", choices=("learned", "ik"), default=None)
    _quiet_argument(blearn)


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
    _backend_argument(rates)
    _quiet_argument(rates)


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
    _quiet_argument(rlearn)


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
    _engines_argument(engines)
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
    _backend_argument(engines)
    _quiet_argument(engines)


def _exploration_arguments(parser: argparse.ArgumentParser, trajectories: str, max_steps: str,
                           local_probability: str | None = None) -> None:
    """How the random policy explores, for ``learn`` and for ``run``'s learning."""
    parser.add_argument("--trajectories", type=COUNT, default=None, help=trajectories)
    parser.add_argument("--max-steps", type=COUNT, default=100, help=max_steps)
    parser.add_argument("--local-probability", type=arguments.probability, default=0.5,
                        help=local_probability)


def _collection_arguments(parser: argparse.ArgumentParser, workers: str) -> None:
    """The collection's processes and the skills driving a simulated world."""
    parser.add_argument("--workers", type=WORKERS, default=None, help=workers)
    _controller_argument(parser)
    parser.add_argument("--policy", default=None,
                        help="the learned skills' policy: a .json description with its .pt "
                        "weights beside it (default: the one shipped in the package; "
                        "`ltl2pddl train-skill [--domain room]` makes another)")
    parser.add_argument("--trust-policy", action="store_true", help=TRUST_POLICY_HELP)


def _controller_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", choices=("learned", "bfs", "ik"), default=None,
                        help="what executes the operators: learned (default; room: the DQN "
                        "controller, blocks-pybullet: the SAC+HER reaching policy), bfs "
                        "(room: shortest paths) or ik (blocks-pybullet: scripted IK)")


class _OneLineParser(argparse.ArgumentParser):
    """argparse's refusals in one line, like every other error of the command line: the
    usage block it prints by default buries the reason, and scripts read one line."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="ltl2pddl",
        description="Learn a world's operators from random exploration, export them as PDDL, "
        "and plan for temporal-logic instructions.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _add_learn_parser(sub)
    _add_solve_parser(sub)
    pddl_commands.add_compile_parser(sub, _encoding_argument, _compile_command)
    pddl_commands.add_map_plan_parser(sub)
    _add_run_parser(sub)
    _add_train_skill_parser(sub)
    _bench_parser(sub)
    _add_experiments_parser(sub)
    return parser


def _add_experiments_parser(sub: Any) -> None:
    from ltl2pddl.app.experiments.domains import DOMAINS
    from ltl2pddl.app.experiments.sweep import PART_NAMES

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
    exp.add_argument("--seed", type=arguments.seed, default=0, help="the first seed")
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
    _backend_argument(exp)
    exp.add_argument("--out", default=None,
                     help="default: out/experiments (with --quick: out/experiments_quick)")
    exp.add_argument("--reuse-unrecorded", action="store_true",
                     help="use job files that have no parameters file beside them (written "
                     "before parameters were recorded, or copied in): by default they are "
                     "refused, since their rows may be another sweep's")
    exp.add_argument("--report-only", action="store_true",
                     help="run nothing: redraw summary.md and the figures from the CSVs --out "
                     "holds (plain or .csv.gz)")
    _quiet_argument(exp)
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


def _backend_argument(parser: Any) -> None:
    from ltl2pddl.backends import BACKENDS

    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="where the jobs run: local processes (default), or Ray: the "
                        "cluster at RAY_ADDRESS, else a local Ray (pip install "
                        "'ltl2pddl[ray]')")
    parser.add_argument("--ray-connect-timeout", type=arguments.seconds_or_zero,
                        default=None, metavar="SECONDS",
                        help="with --backend ray and RAY_ADDRESS: how long to try the "
                        "cluster's address before giving up (default 30)")


def _add_learn_parser(sub: Any) -> None:
    from learners.config import METHODS, LNNConfig  # light: no numpy, no torch
    from ltl2pddl.app import learn_inputs

    learn = sub.add_parser("learn", help="collect data, learn rules, write model and PDDL")
    learn.add_argument("--domain", default=None, help="world to explore (default: room)")
    learn_inputs.add_arguments(learn)
    learn.add_argument("--layout", default=None, help="named layout of the domain")
    _exploration_arguments(
        learn, trajectories="random trajectories K (default: the domain's, 50 for room; "
        "with --pddl, per problem, default 20)",
        max_steps="operators per trajectory",
        local_probability="chance the random policy picks among the skills available where "
        "the agent is, rather than among all groundings (default 0.5)")
    learn.add_argument("--method", choices=METHODS, default="lnn",
                       help="precondition learner: logic network (default) or the "
                       "cluster-and-intersect baseline")
    learn.add_argument("--epochs", type=arguments.int_range(1, 1_000_000),
                       default=LNNConfig.epochs,
                       help="logic network: most training epochs (default %(default)s)")
    learn.add_argument("--conjunctions", type=arguments.int_range(1, 1000),
                       default=LNNConfig.conjunctions,
                       help="logic network: most rules per effect (default %(default)s)")
    learn.add_argument("--unsafe", action="store_true",
                       help="keep only the positive conditions that held at every success "
                       "(the old behaviour, for comparison): plans on the domain may fail in "
                       "the world; by default negative ones are kept too")
    learn.add_argument("--seed", type=arguments.seed, default=0)
    learn.add_argument("--goal", default=None,
                       help="goal atoms of problem.pddl, e.g. 'Visited(r7) & HasKey(red)' "
                       "(default: a room behind a lock)")
    learn.add_argument("--out", required=True, help="directory for the outputs")
    learn.add_argument("--force", action="store_true", help="replace existing outputs")
    _quiet_argument(learn)
    _collection_arguments(
        learn, workers="collection processes (default: 2 for simulated worlds, else 1)")
    _backend_argument(learn)
    learn.set_defaults(func=_learn)


def _add_solve_parser(sub: Any) -> None:
    solve = sub.add_parser("solve", help="plan for an LTL instruction on a learned model or "
                           "on a PDDL domain and problem")
    pddl_commands.add_pddl_input(solve, "model.json written by `learn`")
    solve.add_argument("--formula", default=None,
                       help="LTL over the domain's atoms, e.g. 'F(Visited(r3) & F Visited(r4))' "
                       "or 'F(car-at(car1,port2) & F aboard(car2))' (with --pddl, optional "
                       "when the problem has PDDL3 constraints)")
    solve.add_argument("--planner", default="fast-downward",
                       help="one of " + ", ".join(registry.names()) + " (default: %(default)s)")
    solve.add_argument("--semantics", choices=("cosafe", "ltlf"), default="cosafe",
                       help="co-safe LTL (default: a satisfying finite prefix) or LTLf "
                       "(finite traces, so G constraints hold along the whole plan)")
    _encoding_argument(solve)
    solve.add_argument("--domain", default=None, help="world (default: the model's)")
    solve.add_argument("--layout", default=None, help="layout (default: the model's)")
    solve.add_argument("--seed", type=arguments.seed, default=0, help="seed of the start state")
    solve.add_argument("--timeout", type=arguments.positive_seconds, default=60.0,
                       help="seconds for the whole task, a hard limit: Spot's translation, "
                       "the product's compilation and the planner")
    pddl_commands.add_instruction_options(solve)
    solve.add_argument("--out", default=None, help="write the product PDDL and the plan here "
                       "(with --pddl: the plan, in the original domain's actions)")
    solve.add_argument("--force", action="store_true", help="replace existing outputs")
    solve.add_argument("--execute", action="store_true",
                       help="run the plan in the world and check the formula on its labels")
    _controller_argument(solve)
    solve.set_defaults(func=_solve)


def _add_run_parser(sub: Any) -> None:
    run = sub.add_parser("run", help="follow an LTL instruction in the (simulated) world: "
                         "learn or load the model, plan, execute with the skills, replan")
    run.add_argument("--domain", default=None,
                     help="blocks (executed by the Panda in PyBullet, default), room or "
                     "reacher (the 2-link arm in PyBullet)")
    run.add_argument("--pddl", nargs=2, default=None, metavar=("DOMAIN", "PROBLEM"),
                     help="execute in UP's simulator of this PDDL problem instead: the true "
                     "domain plays the world, --model is what was learned")
    run.add_argument("--formula", required=True,
                     help="LTL over the domain's atoms, e.g. 'F(On(red,blue) & F On(green,red))'")
    run.add_argument("--model", default=None,
                     help="model.json to use; learned and saved there if missing "
                     f"(default: {RUN_DEFAULT_MODEL})")
    run.add_argument("--layout", default=None,
                     help="blocks: the block count, 3..6 (default 4); room: default or "
                     "counterexample; reacher: default, a ball-layout seed N or dag-N")
    run.add_argument("--seed", type=arguments.seed, default=0,
                     help="seed of the start state (and learning)")
    run.add_argument("--planner", default=None,
                     help="any engine `solve` takes (default: fast-downward; reacher: "
                     "fast-downward-opt, whose search is instant on its small products)")
    run.add_argument("--semantics", choices=("cosafe", "ltlf"), default="cosafe")
    _encoding_argument(run)
    run.add_argument("--timeout", type=arguments.positive_seconds, default=60.0,
                     help="seconds per planner call")
    run.add_argument("--max-replans", type=arguments.int_range(0, 1000), default=10)
    run.add_argument("--disturb", type=arguments.probability, default=0.0, metavar="P",
                     help="blocks: after each successful skill, with probability P someone "
                     "else moves a cube (to watch the run replan)")
    run.add_argument("--costs", choices=("critic", "unit"), default=None,
                     help="edge costs: the reaching policy's critic (default for blocks) or "
                     "unit (shortest plan)")
    run.add_argument("--gif", default=None, help="write an animated GIF of the run here")
    run.add_argument("--frames", default=None, help="write the PNG frames into this folder")
    run.add_argument("--force", action="store_true",
                     help="replace an existing GIF, frames or adapted model")
    adaptation.add_arguments(run)
    _quiet_argument(run)
    _exploration_arguments(run, trajectories="learning: random trajectories K (default 100)",
                           max_steps="learning: steps per trajectory")
    _collection_arguments(run, workers="learning: processes")
    run.set_defaults(func=_run)


def _add_train_skill_parser(sub: Any) -> None:
    train = sub.add_parser("train-skill", help="retrain a skill policy: the Panda's reaching "
                           "policy (SAC + HER) that the blocks skills are composed from; with "
                           "--domain room the DQN controller executing FromTo; with --domain "
                           "reacher the 2-link arm's reaching policy (SAC + HER)")
    train.add_argument("--domain", choices=tuple(TRAIN_DEFAULTS), default="blocks")
    train.add_argument("--steps", type=arguments.int_range(TRAIN_MIN_STEPS, 100_000_000),
                       default=None,
                       help="environment steps (blocks: default 40000, about 98%% of targets "
                       "at 5 mm; room: default 600000; reacher: default 60000, about 17 CPU "
                       "minutes)")
    train.add_argument("--seed", type=arguments.seed, default=0)
    train.add_argument("--out", default=None,
                       help="where to save the policy's description, its weights going beside "
                       "it as .pt (default: out/skills/reach_sac.json, room_dqn.json or "
                       "reacher_sac.json; the package's own are in skills/<domain>/data)")
    train.add_argument("--skill-trials", type=arguments.int_range(0, 100_000), default=None,
                       help="then measure it (0: skip): blocks, each skill this many times "
                       "(default 20); room, this many passable and as many blocked moves in "
                       "random layouts (default 1000); reacher, this many single reaches and "
                       "a quarter as many chains of five (default 200, at least 4)")
    train.add_argument("--force", action="store_true", help="replace an existing file")
    _quiet_argument(train)
    train.set_defaults(func=_train_skill)


def _policy_argument(args: argparse.Namespace) -> str | None:
    """``--policy`` checked for the domain it drives (Room's DQN, the Reacher's or the
    Panda's SAC)."""
    domain = getattr(args, "domain", None)
    if domain in ("room", "reacher"):
        if args.trust_policy:
            raise InputError(f"--trust-policy converts SB3 zips of the Panda's reaching "
                             f"policy; {domain} policies are only read as .json + .pt")
        if domain == "reacher":
            from skills.reacher.policy_file import reacher_policy_argument

            return reacher_policy_argument(args.policy)
        from skills.room.policy_file import room_policy_argument

        return room_policy_argument(args.policy)
    from skills.blocks.reach import policy_argument

    return policy_argument(args.policy, args.trust_policy)


def main(argv: list[str] | None = None) -> int:
    """Run one command. A user's mistake (any :class:`Ltl2pddlError`) prints one
    ``ltl2pddl: error: ...`` report and returns 2, like argparse's own errors; SIGINT and
    SIGTERM stop every planner process, print one line and return 130 / 143; jobs of a
    batch that failed (``JobsFailed``) print their names and reasons and return 3; anything
    else is a bug and keeps its traceback. The codes are the README's "Errors and exit
    codes"."""
    args = build_parser().parse_args(argv)
    # the commands say it in their own words (reports.rule_warnings), once
    warnings.filterwarnings("ignore", message="learn_model learned no rules",
                            category=UserWarning)
    with signals_as_exceptions() as received:
        try:
            if getattr(args, "policy", None) is not None:  # checked once, before any work
                args.policy = _policy_argument(args)
            if getattr(args, "ray_connect_timeout", None) is not None:
                from ltl2pddl.backends.ray_backend import CONNECT_VARIABLE

                os.environ[CONNECT_VARIABLE] = repr(args.ray_connect_timeout)
            code = int(args.func(args))
        except JobsFailed as exc:  # not the user's input: jobs that ran and failed
            print(f"ltl2pddl: error: {exc}", file=sys.stderr)
            return 3
        except OutputNotWritten as exc:  # the work was done and its answer printed
            print(f"ltl2pddl: error: {exc}", file=sys.stderr)
            return 1
        except Ltl2pddlError as exc:
            print(f"ltl2pddl: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            return interrupted(received[0] if received else signal.SIGINT)
        if received:  # the signal's exception was swallowed on the way (see interrupts)
            return interrupted(received[0])
        return code


if __name__ == "__main__":
    sys.exit(main())
