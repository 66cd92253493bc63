"""The whole grid of issue 24's first check: every domain of ``tests/pddl/`` x its six
generated problems x the paper's three families, five sampled tasks each (540 tasks).

Each task is compiled with ``compile_instruction`` and solved by ``fast-downward-opt`` and
``symk-opt``. A plan counts only when UP's simulator replays it on the ORIGINAL problem to
its goal and the formula holds on the trace by our LTLf evaluator (no automaton); the two
optimal engines must give the same cost; and where the exhaustive search of
``tests/pddl_oracle.py`` fits in its state limit (the small problems), its optimum must be
that cost and it must confirm every "unsolvable". ``tests/test_pddl_instructions.py`` runs
the first two problems of each domain in the suite; this script runs all six, in two
processes, and prints a row per problem as it finishes:

    python examples/check_pddl_instructions.py [--tasks 5] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

ENGINES = ("fast-downward-opt", "symk-opt")


@dataclass(frozen=True)
class Row:
    domain: str
    problem: str
    tasks: int
    solved: int
    unsolvable: int
    oracle_checked: int
    """Tasks whose optimum (or unsolvability) the exhaustive search confirmed."""
    engines_agree: int
    failures: tuple[str, ...]
    seconds: float


def check_problem(domain: str, index: int, tasks: int, oracle_states: int) -> Row:
    """Every family's sampled tasks on one generated problem (see the module doc)."""
    from unified_planning.shortcuts import SequentialSimulator

    from ltl2pddl.app.bench.pddl_tasks import sample_pddl_tasks
    from ltl2pddl.compile.instruction import compile_instruction
    from ltl2pddl.engines.status import PlanStatus
    from ltl2pddl.execution.pddl_plan import plan_instruction
    from ltl2pddl.io.pddl_reader import read_pddl_problem
    from ltl2pddl.ltl import FAMILIES, ltl_to_automaton
    from ltl2pddl.ltl.trace import holds_on_trace
    from tests.pddl_oracle import StateLimitExceeded, optimal_plan, plan_cost
    from tests.pddl_problems import domain_file, suite

    started = time.monotonic()
    generated = suite(domain)[index]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{generated.name}.pddl"
        path.write_text(generated.text, encoding="utf-8")
        problem = read_pddl_problem(domain_file(domain), path)
    solved = unsolvable = checked = agree = 0
    failures: list[str] = []

    def replays(plan: object, formula: object) -> bool:
        fluents = {f.name: f for f in problem.fluents}
        atoms = [(a, fluents[a.predicate](*(problem.object(o) for o in a.args)))
                 for a in formula.atoms()]  # type: ignore[attr-defined]
        with SequentialSimulator(problem) as simulator:
            state = simulator.get_initial_state()
            labels = [frozenset(a for a, e in atoms if state.get_value(e).is_true())]
            for step in plan.actions:  # type: ignore[attr-defined]
                state = simulator.apply(state, step.action, step.actual_parameters)
                if state is None:
                    return False
                labels.append(frozenset(a for a, e in atoms if state.get_value(e).is_true()))
            return bool(simulator.is_goal(state)) and holds_on_trace(formula, labels)  # type: ignore[arg-type]

    for number, family in enumerate(FAMILIES):
        for task in sample_pddl_tasks(problem, family, tasks, seed=number):
            instruction = compile_instruction(problem, task.text)
            answers = [plan_instruction(instruction, engine, timeout=300) for engine in ENGINES]
            try:
                oracle = optimal_plan(problem, ltl_to_automaton(task.formula, "cosafe"),
                                      max_states=oracle_states)
                known = True
            except StateLimitExceeded:
                oracle, known = None, False
            statuses = {a.status for a in answers}
            if statuses == {PlanStatus.UNSOLVABLE}:
                unsolvable += 1
                agree += 1
                if known and oracle is not None:
                    failures.append(f"{task.text}: both engines say unsolvable, the search "
                                    f"found a plan of cost {oracle.cost}")
                checked += known
                continue
            if statuses != {PlanStatus.SOLVED}:
                failures.append(f"{task.text}: {[(a.planner, str(a.status)) for a in answers]}")
                continue
            costs = []
            for answer in answers:
                assert answer.plan is not None
                if not replays(answer.plan, task.formula):
                    failures.append(f"{task.text}: {answer.planner}'s plan fails the replay")
                costs.append(plan_cost(problem, answer.plan.actions))
            solved += 1
            agree += costs[0] == costs[1]
            if costs[0] != costs[1]:
                failures.append(f"{task.text}: costs {dict(zip(ENGINES, costs, strict=True))}")
            if known:
                checked += 1
                if oracle is None or oracle.cost != costs[0]:
                    failures.append(f"{task.text}: the search's optimum is "
                                    f"{None if oracle is None else oracle.cost}, the engines' "
                                    f"{costs[0]}")
    return Row(domain, generated.name, tasks * len(FAMILIES), solved, unsolvable, checked,
               agree, tuple(failures), time.monotonic() - started)


def main() -> int:
    from tests.pddl_problems import ALL_DOMAINS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=5, help="per family (default 5)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--oracle-states", type=int, default=3000,
                        help="the exhaustive search's limit of product states (default 3000: "
                        "UP's simulator takes 5-20 ms a state)")
    args = parser.parse_args()
    started = time.monotonic()
    print("| domain | problem | tasks | solved | unsolvable | optimum checked by search "
          "| FD-opt = SymK | failures | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        jobs = [pool.submit(check_problem, d, i, args.tasks, args.oracle_states)
                for d in ALL_DOMAINS for i in range(6)]
        for job in as_completed(jobs):
            row = job.result()
            rows.append(row)
            print(f"| {row.domain} | {row.problem} | {row.tasks} | {row.solved} | "
                  f"{row.unsolvable} | {row.oracle_checked} | {row.engines_agree} | "
                  f"{len(row.failures)} | {row.seconds:.0f} |", flush=True)
    failures = [f for row in rows for f in row.failures]
    total = sum(r.tasks for r in rows)
    print(f"\n{total} tasks on {len(rows)} problems: {sum(r.solved for r in rows)} solved, "
          f"{sum(r.unsolvable for r in rows)} proved unsolvable, "
          f"{sum(r.oracle_checked for r in rows)} checked by exhaustive search, "
          f"{sum(r.engines_agree for r in rows)} with FD-opt and SymK agreeing, "
          f"{len(failures)} failures; {(time.monotonic() - started) / 60:.1f} min")
    for failure in failures:
        print(f"  FAILED {failure}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
