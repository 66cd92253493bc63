"""What a planner call costs besides planning: ``solve`` against the engine called in
this process through unified-planning, on Room products of growing size.

"UP in-process" is what a UP user would run on the same problem: the compilers the
engine needs (``worker.solve_problem``, as ``solve``'s child runs it), then
``OneshotPlanner(name=...).solve``, with no process around it, no validation. ``solve``
adds the forked child with its limits, the plan's way back and UP's PlanValidator.
Its first call of an engine in a process is shown apart: that one imports the engine.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.options import bench_timeout_argument, engines_argument
from ltl2pddl.engines import registry
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.io.files import atomic_write_text

SIZES = (4, 5, 6)
"""Room grids (n x n rooms), a four-room instruction each (``planners.room_instances``)."""

GOAL_FACTOR, GOAL_SECONDS = 1.2, 0.1
"""Issue 14's goal: after the first call, ``solve`` costs at most 1.2 x the in-process
call plus 0.1 s."""


@dataclass(frozen=True)
class OverheadRecord:
    engine: str
    instance: str
    objects: int
    """Objects of the product problem (its size: rooms, colours, automaton states)."""
    up_seconds: float | None
    """Median of the in-process UP calls; None when they did not solve it."""
    first_seconds: float
    later_seconds: float
    """Median of ``solve``'s later calls."""
    engine_seconds: float | None
    """Median of the engine's own solve inside ``solve``'s later calls."""
    status: str

    @property
    def ratio(self) -> float | None:
        return None if not self.up_seconds else self.later_seconds / self.up_seconds

    @property
    def meets_goal(self) -> bool | None:
        if self.up_seconds is None:
            return None
        return self.later_seconds <= GOAL_FACTOR * self.up_seconds + GOAL_SECONDS


def in_process_seconds(problem: Any, engine: str, timeout: float) -> float | None:
    """One call of the engine in this process, as a UP user makes it; None if unsolved."""
    from ltl2pddl.engines.registry import engine as spec_of
    from ltl2pddl.engines.solve import request_for
    from ltl2pddl.engines.worker import prepare, solve_problem

    request = request_for(spec_of(engine), problem, timeout)
    with warnings.catch_warnings():
        prepare()
        started = time.perf_counter()
        reply, plan = solve_problem(problem, request)
        seconds = time.perf_counter() - started
    return seconds if reply["status"] == PlanStatus.SOLVED.value and plan is not None else None


def measure(problem: Any, engine: str, label: str, repeat: int, timeout: float
            ) -> OverheadRecord:
    """``solve`` first, then ``repeat`` more ``solve`` calls and ``repeat`` in-process ones,
    interleaved so that a load change on the machine touches both alike."""
    from ltl2pddl.engines.solve import solve

    first = solve(problem, engine, timeout=timeout)
    later: list[float] = []
    own: list[float] = []
    up: list[float] = []
    status = str(first.status)
    for _ in range(repeat):
        result = solve(problem, engine, timeout=timeout)
        status = str(result.status)
        later.append(result.seconds)
        if result.engine_seconds is not None:
            own.append(result.engine_seconds)
        seconds = in_process_seconds(problem, engine, timeout)
        if seconds is not None:
            up.append(seconds)
    return OverheadRecord(
        engine=engine, instance=label, objects=len(problem.all_objects),
        up_seconds=statistics.median(up) if len(up) == repeat else None,
        first_seconds=first.seconds, later_seconds=statistics.median(later),
        engine_seconds=statistics.median(own) if own else None, status=status)


def run(model: Any, engines: Sequence[str], sizes: Sequence[int] = SIZES, repeat: int = 5,
        timeout: float = 60.0, seed: int = 0,
        progress: Callable[[OverheadRecord], None] | None = None) -> list[OverheadRecord]:
    from ltl2pddl.app.bench.planners import room_instances
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.engines.solve import quiet_up
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula

    quiet_up()
    products = []
    for instance in room_instances(model, sizes, seed):
        automaton = ltl_to_automaton(parse_formula(instance.formula, instance.universe))
        products.append((instance.label, compile_product(
            instance.model, instance.universe, instance.init, automaton).problem))
    records = []
    for engine in engines:
        for label, problem in products:
            record = measure(problem, engine, label, repeat, timeout)
            records.append(record)
            if progress is not None:
                progress(record)
    return records


def _s(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


def table(records: Sequence[OverheadRecord]) -> str:
    lines = ["| engine | instance | objects | UP in-process (s) | solve, first call (s) "
             "| solve, later calls (s) | engine's own solve (s) | later / UP | within "
             f"{GOAL_FACTOR:g}x + {GOAL_SECONDS:g} s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        ratio = "–" if r.ratio is None else f"{r.ratio:.2f}x"
        goal = {True: "yes", False: "no", None: f"– ({r.status})"}[r.meets_goal]
        lines.append(f"| {r.engine} | {r.instance} | {r.objects} | {_s(r.up_seconds)} | "
                     f"{_s(r.first_seconds)} | {_s(r.later_seconds)} | "
                     f"{_s(r.engine_seconds)} | {ratio} | {goal} |")
    return "\n".join(lines)


def summary(records: Sequence[OverheadRecord]) -> str:
    judged = [r for r in records if r.meets_goal is not None]
    met = sum(1 for r in judged if r.meets_goal)
    extra = [r.later_seconds - r.up_seconds for r in judged if r.up_seconds is not None]
    text = (f"within {GOAL_FACTOR:g}x the in-process call + {GOAL_SECONDS:g} s: {met} of "
            f"{len(judged)} cells")
    if extra:
        text += (f"; solve's extra time over UP in-process: median {statistics.median(extra):.3f}"
                 f" s, max {max(extra):.3f} s")
    return text


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench overhead`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "overhead", "what a planner call costs besides planning: solve "
                "against the engine called in-process through UP, on Room products of "
                "growing size: overhead.md", _main)
    engines_argument(p, "default: every installed one of " + ", ".join(registry.names()))
    p.add_argument("--repeat", type=arguments.int_range(1, 100), default=None,
                   help="calls each way per cell (default 5, quick 2)")
    bench_timeout_argument(p, "seconds per planner call")


def _main(args: argparse.Namespace) -> int:
    from ltl2pddl.app.domains import room_model

    out = common.out_dir(args)
    arguments.refuse_existing(out, ("overhead.md",), args.force)
    common.check_engine_names(args.engines)
    engines = args.engines or [n for n in registry.names() if registry.installed(n)]
    sizes = (3, 4) if args.quick else SIZES
    repeat = args.repeat or (2 if args.quick else 5)
    print(f"{len(engines)} engines x {len(sizes)} Room products, {repeat} calls each way; "
          "learning the Room rules once")

    def show(r: OverheadRecord) -> None:
        print(f"  {r.engine:<18} {r.instance:<24} UP {_s(r.up_seconds)} s, solve "
              f"first {r.first_seconds:.3f} s, later {r.later_seconds:.3f} s", flush=True)

    records = run(room_model(args.seed), engines, sizes, repeat, common.timeout(args),
                  args.seed, show)
    text = table(records) + "\n\n" + summary(records)
    atomic_write_text(out / "overhead.md", text + "\n", overwrite=True)
    print("\n" + text + f"\n\nwrote {out / 'overhead.md'}")
    return 0
