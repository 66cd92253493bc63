"""``run --pddl DOMAIN PROBLEM --model M --formula F``: any PDDL problem as a world to follow
instructions in.

UP's simulator of the user's true domain and problem plays the world (``UPWorld``); the
learned model plans. That is how a model learned from a few walks is tried before it meets
a robot: every operator the model's plan takes is executed in the true domain, a failure
shows where the model is wrong, and with ``--adapt`` (the default) the model relearns that
operator from the failure and replans. The problem's ``:goal`` is not part of the
instruction (``--formula`` is; put the goal in it if it should be).
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

from ltl2pddl.app import adaptation, arguments, run_output
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Signature
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError
from ltl2pddl.io.model_file import load_model

DEFAULT_PLANNER = "fast-downward"

_REFUSED = (
    ("domain", None, "--domain names a built-in world; --pddl brings its own"),
    ("layout", None, "--layout is a built-in world's; the PDDL problem is the layout"),
    ("disturb", 0.0, "--disturb moves the PyBullet cubes; UP's simulator has none"),
    ("costs", None, "--costs prices the skills of a built-in world; the PDDL plan is "
                    "shortest (unit costs)"),
    ("gif", None, "--gif films a rendered world; UP's simulator does not render"),
    ("frames", None, "--frames films a rendered world; UP's simulator does not render"),
    ("trajectories", None, "--trajectories is for learning a missing model; learn it with "
                           "`ltl2pddl learn --pddl DOMAIN PROBLEM --out DIR`"),
    ("controller", None, "--controller executes a built-in world's operators"),
    ("policy", None, "--policy is a built-in world's skill file"),
)


def run_pddl(args: argparse.Namespace) -> int:
    """Follow ``--formula`` in the simulator of ``--pddl``'s problem with ``--model``."""
    from ltl2pddl.execution.follow import follow
    from ltl2pddl.io.pddl_reader import read_pddl_problem
    from ltl2pddl.ltl import parse_formula
    from ltl2pddl.ltl.conjunction import instruction_automaton
    from skills.pddl.world import UPWorld

    for name, default, reason in _REFUSED:
        if getattr(args, name, default) != default:
            raise InputError(f"{reason} (drop it with --pddl)")
    if args.model is None:
        raise InputError("run --pddl needs --model, the learned model to plan with (learn one "
                         "with `ltl2pddl learn --pddl DOMAIN PROBLEM --out DIR`, then "
                         "--model DIR/model.json)")
    adaptation.check_options(args)
    args.planner = args.planner or DEFAULT_PLANNER
    registry.require(args.planner)
    domain_path = arguments.input_file(args.pddl[0], "--pddl")
    problem_path = arguments.input_file(args.pddl[1], "--pddl")
    model_path = arguments.input_file(args.model, "--model")
    adaptation.check_outputs(args, model_path)
    model = load_model(model_path)
    problem = read_pddl_problem(domain_path, problem_path)
    with contextlib.closing(UPWorld(problem)) as world:
        _check_vocabulary(model, world.universe.signature, model_path, problem_path)
        formula = parse_formula(args.formula, world.universe, semantics=args.semantics)
        automaton = instruction_automaton(formula, args.semantics, args.encoding)
        adapt = adaptation.relearner(args, model_path, model)
        print(f"world: UP's simulator of {problem_path} ({domain_path}); model: {model_path} "
              f"({len(model.rules)} rules)")
        print(f"formula ({args.semantics}): {formula}")
        result = follow(world, model, automaton, args.planner, timeout=args.timeout,
                        max_replans=args.max_replans,
                        observer=run_output.observer(args.planner, automaton), adapt=adapt)
        return run_output.finish(result, Path(model_path), args.force)


def _check_vocabulary(model: LearnedModel, signature: Signature, model_path: Path,
                      problem_path: Path) -> None:
    """The model must speak the problem's predicates and operators (by name and types)."""
    mine, theirs = model.signature, signature
    if (mine.predicates, mine.operators) == (theirs.predicates, theirs.operators):
        return
    names = {p.name for p in mine.predicates} | {o.name for o in mine.operators}
    other = {p.name for p in theirs.predicates} | {o.name for o in theirs.operators}
    missing, extra = sorted(other - names), sorted(names - other)
    detail = "; ".join(part for part in (
        f"the problem's domain has {', '.join(missing)}, the model not" if missing else "",
        f"the model has {', '.join(extra)}, the domain not" if extra else "") if part) \
        or "their parameter types differ"
    raise InputError(f"{model_path} was learned over another vocabulary than {problem_path}'s "
                     f"domain ({detail})")
