"""Benchmark: how ``ltl2pddl-vi`` grounds a product, and what dropping unread fluents saves.

    python examples/vi_grounding.py [--domain room] [--tasks 2] [--trajectories 20]

For each of the experiments' first training tasks per family, on a model learned from
random data: the ground actions and the wall time of UP's grounder against the engine's
templates (``ltl2pddl.engines.vi.lifted``), whether they ground the same actions, and the
reachable states of the product with every fluent against those left once the fluents
nothing reads are dropped, with the optimal cost of both.
"""

from __future__ import annotations

import argparse
import time

from learners import learn_model
from ltl2pddl.app.experiments.domains import DOMAINS, subgoals, twin_world
from ltl2pddl.app.experiments.tasks import task_list
from ltl2pddl.compile.product import compile_product
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines.vi.engine import _explore, _ground_with_up
from ltl2pddl.engines.vi.lifted import ground_lifted
from ltl2pddl.engines.vi.mdp import solve_mdp
from ltl2pddl.ltl import ltl_to_automaton
from ltl2pddl.ltl.samplers import FAMILIES


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", choices=DOMAINS, default="room")
    parser.add_argument("--tasks", type=int, default=2, help="per family")
    parser.add_argument("--trajectories", type=int, default=20, help="of 100 operators")
    args = parser.parse_args()
    world = twin_world(args.domain)
    model = learn_model(collect_dataset(world, args.trajectories, 100, seed=1), seed=0,
                        progress=False)
    init = world.reset(seed=3)
    print("| task | ground actions | UP's grounder (s) | templates (s) | same groundings "
          "| states | states, unread fluents dropped | optimal cost (both) |")
    print("|---|---|---|---|---|---|---|---|")
    for family in FAMILIES:
        for task in task_list(args.domain, family, "train", args.tasks,
                              subgoals(args.domain, world)):
            problem = compile_product(model, world.universe, init,
                                      ltl_to_automaton(task.formula)).problem
            started = time.perf_counter()
            by_up = _ground_with_up(problem, None)
            up_seconds = time.perf_counter() - started
            started = time.perf_counter()
            by_templates = ground_lifted(problem, None)
            template_seconds = time.perf_counter() - started
            same = ([(a.action.name, a.parameters, a.cost) for a in by_up.actions]
                    == [(a.action.name, a.parameters, a.cost) for a in by_templates.actions])
            whole = _explore(by_templates, 10**6, None)
            small = _explore(by_templates.relevant(), 10**6, None)
            costs = {solve_mdp(whole).value[0], solve_mdp(small).value[0]}
            text = task.text.replace("|", "\\|")
            print(f"| {text} | {len(by_templates.actions)} | {up_seconds:.2f} | "
                  f"{template_seconds:.3f} | {'yes' if same else 'NO'} | {whole.n_states} | "
                  f"{small.n_states} | {' / '.join(f'{c:g}' for c in sorted(costs))} |")


if __name__ == "__main__":
    main()
