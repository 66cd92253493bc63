"""Negated existential preconditions and Fast Downward: what the planner wrapper changes.

    python examples/fd_axioms.py [--rooms 12] [--parcels 8] [--timeout 60]

A porter robot carries parcels with two hands, in a domain with no ``empty`` predicate:
a hand is free when it holds nothing. The learner can only say that as
``¬∃Q holds(?h,Q)``, and Fast Downward compiles such a precondition into axioms. By
default its heuristics compute how each derived atom becomes false exactly, which can
explode; ``ltl2pddl``'s ``fast-downward`` planner runs LAMA with
``axioms=approximate_negative`` whenever a problem has quantified conditions. This
script learns the domain from random walks, exports it, and solves one problem both ways
(each in its own process, under the same hard timeout), and prints what each took.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

DOMAIN = """\
(define (domain porter-no-empty)
  (:requirements :strips)
  (:predicates (room ?r) (parcel ?p) (hand ?h) (robot-in ?r) (lies-in ?p ?r) (holds ?h ?p))
  (:action go
    :parameters (?from ?to)
    :precondition (and (room ?from) (room ?to) (robot-in ?from))
    :effect (and (robot-in ?to) (not (robot-in ?from))))
  (:action pick
    :parameters (?p ?r ?h)
    :precondition (and (parcel ?p) (room ?r) (hand ?h) (lies-in ?p ?r) (robot-in ?r)
                       (not (exists (?q) (holds ?h ?q))))
    :effect (and (holds ?h ?p) (not (lies-in ?p ?r))))
  (:action drop
    :parameters (?p ?r ?h)
    :precondition (and (parcel ?p) (room ?r) (hand ?h) (holds ?h ?p) (robot-in ?r))
    :effect (and (lies-in ?p ?r) (not (holds ?h ?p)))))
"""


def problem_text(rooms: int, parcels: int, seed: int) -> str:
    """Parcels in random rooms, each to be brought to another room."""
    rng = random.Random(seed)
    room_names = [f"room{i}" for i in range(rooms)]
    parcel_names = [f"parcel{i}" for i in range(parcels)]
    init = [f"(room {r})" for r in room_names] + [f"(parcel {p})" for p in parcel_names]
    init += ["(hand left)", "(hand right)", f"(robot-in {room_names[0]})"]
    goal = []
    for parcel in parcel_names:
        here, there = rng.sample(room_names, 2)
        init.append(f"(lies-in {parcel} {here})")
        goal.append(f"(lies-in {parcel} {there})")
    objects = " ".join(room_names + parcel_names + ["left", "right"])
    return (f"(define (problem porter-{rooms}-{parcels}) (:domain porter-no-empty)\n"
            f"  (:objects {objects})\n  (:init {' '.join(init)})\n"
            f"  (:goal (and {' '.join(goal)})))\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rooms", type=int, default=12)
    parser.add_argument("--parcels", type=int, default=8)
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from learners import learn_model
    from ltl2pddl.engines.solve import quiet_up, solve
    from ltl2pddl.io.pddl_reader import (
        goal_atoms_from_up,
        initial_state_from_up,
        read_pddl_problem,
        universe_from_up,
    )
    from ltl2pddl.io.pddl_writer import model_to_up_problem
    from skills.pddl.world import random_walk_dataset

    quiet_up()
    folder = Path(tempfile.mkdtemp(prefix="fd-axioms-"))
    (folder / "domain.pddl").write_text(DOMAIN)
    walks = []
    for i in range(3):
        path = folder / f"train{i}.pddl"
        path.write_text(problem_text(5, 6, args.seed + i))
        walks.append(random_walk_dataset(read_pddl_problem(folder / "domain.pddl", path),
                                         40, 100, seed=args.seed + i))
    model = learn_model(walks, progress=False, seed=args.seed)
    print(f"learned from {sum(len(w) for w in walks)} transitions of random walks:")
    for rule in model.rules:
        print(f"   {rule.format()}")
    target = folder / "target.pddl"
    target.write_text(problem_text(args.rooms, args.parcels, args.seed + 100))
    problem = read_pddl_problem(folder / "domain.pddl", target)
    exported = model_to_up_problem(model, universe_from_up(problem),
                                   initial_state_from_up(problem), goal_atoms_from_up(problem))
    print(f"\nsolving porter with {args.rooms} rooms and {args.parcels} parcels on the "
          f"learned domain (timeout {args.timeout:g} s):")
    settings: tuple[tuple[str, dict[str, str] | None], ...] = (
        ("LAMA, Fast Downward's default axioms", {}),
        ("LAMA, axioms=approximate_negative (ltl2pddl's default)", None),
    )
    for label, params in settings:
        started = time.perf_counter()
        result = solve(exported.problem, "fast-downward", timeout=args.timeout, params=params)
        seconds = time.perf_counter() - started
        length = len(result.plan.actions) if result.plan is not None else "-"
        print(f"   {label}: {result.status.value} in {seconds:.2f} s, plan length {length}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
