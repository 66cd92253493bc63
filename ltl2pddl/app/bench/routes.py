"""``bench routes``: our product against UP's PDDL3 trajectory constraints, with the same
engine and limits, on the Room instances PDDL3 expresses exactly (``pddl3_problem`` says
which: sequential instructions over ``Visited``)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.planners import Instance, formula_instances, room_instances
from ltl2pddl.app.options import engines_argument, planner_limits
from ltl2pddl.io.files import atomic_write_text


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench routes`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "routes", "our product against UP's PDDL3 trajectory constraints: "
                "routes.md", _main)
    engines_argument(p, "the first is used (default: fast-downward-opt)")
    planner_limits(p)


def _main(args: argparse.Namespace) -> int:
    from ltl2pddl.app.domains import room_model

    args.timeout = common.timeout(args)
    out = common.out_dir(args)
    arguments.refuse_existing(out, ("routes.md",), args.force)
    common.check_engine_names(args.engines)
    target = out / "routes.md"
    room = room_model(args.seed)
    sizes = (3, 4) if args.quick else (3, 4, 5, 6)
    lengths = (2,) if args.quick else (2, 3, 4, 5)
    instances = (room_instances(room, sizes, args.seed)
                 + [i for i in formula_instances(room, lengths, args.seed,
                                                 subgoal="Visited")  # PDDL3 needs
                    if i.family == "sequential"])
    engine = args.engines[0] if args.engines else "fast-downward-opt"
    records = compare_routes(
        instances, engine, args.timeout, args.memory_mb,
        lambda r: print(f"  {r.instance:<24} {r.route:<8} compile {r.compile_seconds:5.2f} s, "
                        f"{r.actions:5d} actions, {r.status} in {r.plan_seconds:.1f} s",
                        flush=True),
    )
    table = routes_table(records)
    atomic_write_text(target, table + "\n", overwrite=True)
    print("\n" + table + f"\n\nwrote {target}")
    return 0


@dataclass(frozen=True)
class RouteRecord:
    instance: str
    route: str  # "product" | "pddl3"
    compile_seconds: float
    actions: int
    fluents: int
    engine: str
    status: str
    plan_seconds: float
    length: int | None


def compare_routes(
    instances: Sequence[Instance], engine: str = "fast-downward-opt", timeout: float = 60.0,
    memory_mb: int | None = 4096, progress: Callable[[RouteRecord], None] | None = None,
) -> list[RouteRecord]:
    """Our product against UP's PDDL3 route, on the instances PDDL3 expresses exactly."""
    import time

    from ltl2pddl.app.bench.taskcheck import solve_and_check
    from ltl2pddl.compile.pddl3 import NotExpressible, pddl3_problem
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.engines.solve import solve
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula

    records = []
    for inst in instances:
        formula = parse_formula(inst.formula, inst.universe)
        try:
            route3 = pddl3_problem(inst.model, inst.universe, inst.init, formula)
        except NotExpressible:
            continue
        started = time.perf_counter()
        product = compile_product(inst.model, inst.universe, inst.init,
                                  ltl_to_automaton(formula))
        product_seconds = time.perf_counter() - started
        answer = solve_and_check(product, inst.model, engine, timeout, memory_mb)
        length = len(answer.plan) if answer.plan is not None else None
        rows = [RouteRecord(inst.label, "product", product_seconds,
                            len(product.problem.actions), len(product.problem.fluents),
                            engine, answer.status, answer.seconds, length)]
        result3 = solve(route3.compiled, engine, timeout=timeout, memory_mb=memory_mb)
        actions, fluents = route3.size
        rows.append(RouteRecord(inst.label, "pddl3", route3.compile_seconds, actions, fluents,
                                engine, result3.status, result3.seconds,
                                len(result3.plan.actions) if result3.plan is not None
                                else None))
        for row in rows:
            records.append(row)
            if progress is not None:
                progress(row)
    return records


def routes_table(records: Sequence[RouteRecord]) -> str:
    lines = ["| instance | route | compile (s) | actions | fluents | planner | status | "
             "plan (s) | length |", "|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        lines.append(f"| {r.instance} | {r.route} | {r.compile_seconds:.2f} | {r.actions} | "
                     f"{r.fluents} | {r.engine} | {r.status} | {r.plan_seconds:.1f} | "
                     f"{'' if r.length is None else r.length} |")
    return "\n".join(lines)
