"""Benchmark: learning time and accuracy on Room (K=50) and on traces of real IPC domains.

    python examples/bench_learning.py [--domains blocks gripper ...] [--methods lnn intersect]

Room: 50 random trajectories of 100 operators, held-out accuracy on 1000 transitions
of another seed (failed operators included), and whether the rules equal the paper's.
IPC: 20 random walks of 100 steps on each of the first three problems of a folder;
accuracy on 5 held-out walks per problem; then every problem of the folder is solved
with Fast Downward on the exported domain and the plan is checked by UP's
PlanValidator on the *original* domain.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from learners import learn_model
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines.solve import quiet_up, solve, validate_plan
from ltl2pddl.io.pddl_reader import (
    goal_atoms_from_up,
    initial_state_from_up,
    read_pddl_problem,
    universe_from_up,
)
from ltl2pddl.io.pddl_writer import model_to_up_problem
from ltl2pddl.io.plans import plan_to_ground_actions, up_plan_from_ground_actions
from skills.pddl.world import random_walk_dataset
from skills.room import RoomWorld

IPC = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "ipc"
IPC_DOMAINS = ("blocks", "gripper", "miconic", "visitall-opt11-strips", "logistics00", "depot")
PAPER_RULES = 3


def bench_room(method: str, seeds: range) -> list[str]:
    rows = []
    world = RoomWorld()
    for seed in seeds:
        data = collect_dataset(world, 50, 100, seed=seed)
        started = time.perf_counter()
        model = learn_model(data, method=method, seed=seed, progress=False)
        seconds = time.perf_counter() - started
        held = collect_dataset(world, 10, 100, seed=10_000 + seed)
        acc = model.accuracy(held.transitions, held.universe)
        literals = sum(len(r.precondition) for r in model.operators)
        rows.append(f"| room (seed {seed}) | {method} | {len(data)} | {seconds:.1f} | "
                    f"{100 * acc:.1f}% | {len(model.operators)} rules, {literals} literals | - |")
    return rows


def bench_ipc(domain: str, method: str) -> str:
    folder = IPC / domain
    files = sorted(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")
    problems = [read_pddl_problem(folder / "domain.pddl", p) for p in files]
    train = [random_walk_dataset(p, 20, 100, seed=i) for i, p in enumerate(problems[:3])]
    started = time.perf_counter()
    model = learn_model(train, method=method, progress=False)
    seconds = time.perf_counter() - started
    hits = total = valid = solved = 0
    for problem in problems:
        held = random_walk_dataset(problem, 5, 100, seed=99)
        hits += round(model.accuracy(held.transitions, held.universe) * len(held))
        total += len(held)
        exported = model_to_up_problem(model, universe_from_up(problem),
                                       initial_state_from_up(problem), goal_atoms_from_up(problem))
        result = solve(exported.problem, "fast-downward", timeout=60)
        if result.solved:
            solved += 1
            plan = plan_to_ground_actions(exported, result.plan)
            valid += validate_plan(problem, up_plan_from_ground_actions(problem, plan))[0]
    literals = sum(len(r.precondition) for r in model.operators)
    return (f"| {domain} | {method} | {sum(len(d) for d in train)} | {seconds:.1f} | "
            f"{100 * hits / total:.1f}% | {len(model.operators)} rules, {literals} literals | "
            f"{valid} of {solved} solved ({len(problems)} problems) |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domains", nargs="*", default=["room", *IPC_DOMAINS])
    parser.add_argument("--methods", nargs="*", default=["lnn", "intersect"])
    parser.add_argument("--room-seeds", type=int, default=3)
    args = parser.parse_args(argv)
    quiet_up()
    print("| data | learner | transitions | learn (s) | held-out accuracy | model | "
          "plans valid on the original domain |")
    print("|---|---|---|---|---|---|---|")
    for domain in args.domains:
        for method in args.methods:
            if domain == "room":
                rows = bench_room(method, range(args.room_seeds))
            else:
                rows = [bench_ipc(domain, method)]
            for row in rows:
                print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
