"""``ltl2pddl run``: follow an instruction in a world, end to end: load or learn the model,
plan, execute with the skills, watch the labels, replan, learn while acting, film."""

from __future__ import annotations

import argparse
import contextlib
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import adaptation, arguments, reports, run_output
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import (
    RefusingToOverwrite,
    file_set,
)
from ltl2pddl.io.model_file import load_model, save_model

if TYPE_CHECKING:
    from ltl2pddl.app.domains import DomainSpec
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.symbols import GroundAction
    from ltl2pddl.core.world import SymbolicWorld
    from skills.recording import FrameRecorder
from ltl2pddl.app.options import (
    collection_arguments,
    exploration_arguments,
    quiet_argument,
    seed_argument,
    semantics_and_encoding,
)
from ltl2pddl.app.worlds import (
    check_vocabulary,
    collect,
    instruction,
    remove_owned,
    warn_order,
    world_factory,
)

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
    make_world = world_factory(spec, args)
    with contextlib.closing(world_factory(spec, args, args.disturb)()) as world:
        formula, automaton = instruction(args, world)
        model = _run_model(spec, args, make_world, world)
        adapt = adaptation.relearner(args, model_path, model)
        print(f"formula ({args.semantics}): {formula}")
        warn_order(formula, model)
        if getattr(automaton, "components", None) is None:
            print(f"automaton: {len(automaton.states)} states, accepting "
                  f"{', '.join(f'q{q}' for q in sorted(automaton.accepting))}")
        else:
            print(f"{reports.automaton_line(automaton)}, accepting when every one accepts")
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

    model_path = Path(args.model or RUN_DEFAULT_MODEL.format(domain=spec.name))
    if model_path.exists():
        model = load_model(model_path)
        check_vocabulary(model, world, model_path, spec.name)
        print(f"model: {model_path} ({len(model.rules)} rules)")
        return model
    print(f"no model at {model_path}: learning one in {spec.name} first"
          + (" (K=100 takes about 15 min on 2 cores; --trajectories 10 already gives "
             "the blocks rules)" if spec.simulated and not args.trajectories else ""))
    dataset = collect(spec, args, make_world, world)
    model = learn_model(dataset, seed=args.seed, progress=not args.quiet)
    model.metadata["world"] = {"domain": spec.name, "layout": args.layout, "seed": args.seed}
    with file_set(model_path.parent, (model_path.name, DATA_NAME),
                  overwrite=args.force) as stage:  # the model with its data, for --adapt
        save_model(model, stage / model_path.name)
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
            remove_owned(frames, [f for f in frames.glob("frame_*.png")
                                   if FRAME_NAME.fullmatch(f.name)])
        paths = recorder.write_pngs(frames, overwrite=force)
        print(f"wrote {len(paths)} frames to {frames}/")
    if gif is not None:
        recorder.write_gif(gif, overwrite=force)
        print(f"wrote {gif} ({len(recorder.frames)} frames)")


FRAME_NAME = re.compile(r"frame_\d{4,}\.png")
"""The names ``FrameRecorder.write_pngs`` gives; only these are removed by --force."""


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


def add_parser(sub: Any) -> None:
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
    seed_argument(run, "seed of the start state (and learning)")
    run.add_argument("--planner", default=None,
                     help="any engine `solve` takes (default: fast-downward; reacher: "
                     "fast-downward-opt, whose search is instant on its small products)")
    semantics_and_encoding(run)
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
    quiet_argument(run)
    exploration_arguments(run, trajectories="learning: random trajectories K (default 100)",
                           max_steps="learning: steps per trajectory")
    collection_arguments(run, workers="learning: processes")
    run.set_defaults(func=_run)
