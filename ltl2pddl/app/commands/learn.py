"""``ltl2pddl learn``: explore a domain (or read traces, or walk a PDDL problem), learn the
rules, write the dataset, the model and its PDDL."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ltl2pddl.app import arguments, reports
from ltl2pddl.app.options import (
    backend_argument,
    collection_arguments,
    exploration_arguments,
    quiet_argument,
    seed_argument,
)
from ltl2pddl.app.worlds import collect, world_factory
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_text, file_set
from ltl2pddl.io.model_file import save_model

LEARN_OUTPUTS = ("dataset.jsonl", "model.json", "domain.pddl", "problem.pddl", "rules.txt")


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
    arguments.refuse_existing(out, LEARN_OUTPUTS, args.force)
    make_world = world_factory(spec, args)
    world = make_world()
    init = world.reset(seed=args.seed)
    if args.goal is not None and not args.goal.strip():
        raise InputError("--goal is empty; give atoms such as 'Visited(r7) & HasKey(red)', or "
                         "leave --goal out for the domain's default goal")
    goal = parse_atoms(args.goal, world.universe) if args.goal else spec.default_goal(init)
    dataset = collect(spec, args, make_world, world)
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
        save_model(model, stage / "model.json")
        write_pddl(exported, stage / "domain.pddl", stage / "problem.pddl")
        atomic_write_text(stage / "rules.txt", rules + "\n")
    print(f"\ngoal of problem.pddl: {' & '.join(str(a) for a in goal)}")
    print(f"wrote {', '.join(LEARN_OUTPUTS)} to {out}/")
    return 0


def add_parser(sub: Any) -> None:
    from learners.config import METHODS, LNNConfig  # light: no numpy, no torch
    from ltl2pddl.app import learn_inputs

    learn = sub.add_parser("learn", help="collect data, learn rules, write model and PDDL")
    learn.add_argument("--domain", default=None, help="world to explore (default: room)")
    learn_inputs.add_arguments(learn)
    learn.add_argument("--layout", default=None, help="named layout of the domain")
    exploration_arguments(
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
    seed_argument(learn)
    learn.add_argument("--goal", default=None,
                       help="goal atoms of problem.pddl, e.g. 'Visited(r7) & HasKey(red)' "
                       "(default: a room behind a lock)")
    learn.add_argument("--out", required=True, help="directory for the outputs")
    learn.add_argument("--force", action="store_true", help="replace existing outputs")
    quiet_argument(learn)
    collection_arguments(
        learn, workers="collection processes (default: 2 for simulated worlds, else 1)")
    backend_argument(learn)
    learn.set_defaults(func=_learn)
