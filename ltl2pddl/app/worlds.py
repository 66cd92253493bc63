"""What several commands build from their arguments: the domain's world, the random
exploration, a learned model in the world it was learned in, and the instruction over that
world's atoms."""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments, reports
from ltl2pddl.errors import InputError
from ltl2pddl.io.model_file import load_model

if TYPE_CHECKING:
    from ltl2pddl.app.domains import DomainSpec
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.data.dataset import Dataset
    from ltl2pddl.ltl.formula import Formula

def world_factory(spec: DomainSpec, args: argparse.Namespace, disturbance: float = 0.0
                   ) -> Callable[[], SymbolicWorld]:
    """A picklable world factory (parallel collection builds one world per process).
    ``disturbance`` is for execution only: data are never collected with it."""
    skills: dict[str, Any] = {}
    if spec.controllers or getattr(args, "controller", None) is not None:
        skills.update(controller=controller_choice(spec, args),
                      policy=getattr(args, "policy", None))
    if spec.simulated:
        skills["disturbance"] = disturbance
    elif disturbance:
        raise InputError(f"--disturb applies to simulated worlds; {spec.name} has none")
    return functools.partial(spec.make_world, args.layout, **skills)


def controller_choice(spec: DomainSpec, args: argparse.Namespace) -> str:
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


def collect(spec: DomainSpec, args: argparse.Namespace,
             make_world: Callable[[], SymbolicWorld], world: SymbolicWorld) -> Dataset:
    """The paper's random exploration; simulated worlds in parallel processes."""
    from ltl2pddl.data.collect import collect_dataset, collect_parallel

    trajectories = args.trajectories or spec.default_trajectories
    workers = args.workers or (min(2, os.cpu_count() or 1) if spec.simulated else 1)
    skills = (f", {controller_choice(spec, args)} controller" if spec.controllers else "")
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


def check_vocabulary(model: LearnedModel, world: SymbolicWorld, path: str | Path,
                      world_name: str) -> None:
    """A model is only meaningful in a world with its predicates and operators."""
    sig, wsig = model.signature, world.universe.signature
    if (sig.predicates, sig.operators) != (wsig.predicates, wsig.operators):
        raise InputError(
            f"{path} was learned over another vocabulary than the {world_name} world "
            f"(predicates {[p.name for p in sig.predicates]})"
        )


def formula_of(args: argparse.Namespace, world: SymbolicWorld) -> Formula:
    """``--formula`` checked against the world's atoms: a typo is answered here, before any
    planner or automaton library is imported."""
    from ltl2pddl.ltl import parse_formula

    return parse_formula(args.formula, world.universe, semantics=args.semantics)


def automaton_of(formula: Formula, args: argparse.Namespace,
                 seconds: float | None = None) -> Any:
    """The checked formula's automaton (``--encoding``; Spot's translation given ``seconds``
    at most)."""
    from ltl2pddl.ltl.conjunction import _instruction_automaton

    # checked at the command line's door: formula_of parsed it, argparse chose the rest
    return _instruction_automaton(formula, args.semantics, args.encoding, seconds)


def instruction(args: argparse.Namespace, world: SymbolicWorld,
                seconds: float | None = None) -> tuple[Formula, Any]:
    """The user's formula, checked against the world's atoms, and its automaton."""
    formula = formula_of(args, world)
    return formula, automaton_of(formula, args, seconds)


def warn_order(formula: Formula, model: LearnedModel) -> None:
    """Once, on stderr: the formula seems to order atoms that never become false (Visited)."""
    from ltl2pddl.ltl.monotone import monotone_order_warnings

    for message in monotone_order_warnings(formula, model):
        print(f"warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def model_in_world(args: argparse.Namespace
                    ) -> Iterator[tuple[LearnedModel, str, SymbolicWorld]]:
    """``--model`` loaded, with the world it was learned in (``--domain`` and ``--layout``,
    by default the model's own), whose vocabulary it must have; the world closed after."""
    from ltl2pddl.app.domains import domain

    model = load_model(arguments.input_file(args.model, "--model"))
    origin = world_of(model, args.model)
    domain_name = args.domain or origin.get("domain") or "room"
    spec = domain(domain_name)
    args.layout = args.layout or origin.get("layout")
    with contextlib.closing(world_factory(spec, args)()) as world:
        check_vocabulary(model, world, args.model, domain_name)
        if not model.rules:
            for warning in reports.rule_warnings(model):
                print(f"{warning} ({args.model})", file=sys.stderr)
        yield model, domain_name, world


def model_files(args: argparse.Namespace) -> tuple[str, str, str]:
    """``--model`` for ``compile`` and ``map-plan``'s route: the learned model exported as
    PDDL in its world's start state (``--domain``, ``--layout``, ``--seed``), as ``solve``
    plans on it."""
    from ltl2pddl.io.pddl_writer import model_to_up_problem

    with model_in_world(args) as (model, domain_name, world):
        exported = model_to_up_problem(model, world.universe, world.reset(seed=args.seed),
                                       None, name=f"{domain_name}-task")
    return exported.domain_pddl, exported.problem_pddl, f"{args.model} in {domain_name}"


def world_of(model: LearnedModel, path: str) -> dict[str, str]:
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


def remove_owned(folder: Path, files: list[Path]) -> None:
    """``--force`` replaces a whole output set: remove the files of the previous one that
    this command writes (and no other file in ``folder``) before writing the new set."""
    for path in files:
        try:
            path.unlink(missing_ok=True)
        except OSError as exc:
            raise InputError(f"cannot replace {path} in {folder}: {exc.strerror or exc}"
                             ) from None
