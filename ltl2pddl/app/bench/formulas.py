"""``ltl2pddl bench formulas``: every encoding, and plan4past, as instructions grow.

Families (``formula_text``) over ``n`` atom occurrences, n = 2 … 64: ordered visits
(``sequential``), an OR of two sequences (``or_sequences``), the paper's recursive family
with two-way choices (``recursive``), conjunctions of eventualities (``conjunctions``), and
a nested mix with an until in every group of four (``mixed``, which no witness takes and
no pure-past goal says). Atoms are Room's ``At(r)`` (16 rooms) and the blocks' ``On(x,y)``
(12 pairs), repeated past those, never twice in a row.

Each task is the learned model's problem (Room: K = 50, seed 0; blocks: the symbolic
world's), exported as PDDL and read back, as a user's would be (``pddl_goals.Instance``),
its goal replaced by the instruction. Routes: ours with each encoding (``single``,
``parallel`` for conjunctions, ``linear``, ``auto``), compiled once and planned by LAMA
(``fast-downward``) and A* with LM-cut (``fast-downward-opt``); and plan4past on the
pure-past equivalent where there is one (``plan4past_peer.past_goal``), planned by LAMA and
by A* with hmax (its conditional effects). Every plan is checked on the original problem
and through the instruction's automaton (``pddl_goals``); the optimal routes must agree on
the length.
"""

from __future__ import annotations

import argparse
import csv
import io
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.options import bench_timeout_argument
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_text

if TYPE_CHECKING:
    from ltl2pddl.app.bench import pddl_goals

FAMILIES = ("sequential", "or_sequences", "recursive", "conjunctions", "mixed")
SIZES = (2, 4, 8, 16, 32, 64)
QUICK_SIZES = (2, 4, 8, 16)
DOMAINS = ("room", "blocks")
ENCODINGS = ("single", "parallel", "linear", "auto")
PLANNERS = ("fast-downward", "fast-downward-opt")
ROOMS = [f"r{i}" for i in (3, 7, 12, 5, 9, 14, 2, 11, 16, 6, 1, 10, 15, 4, 13, 8)]


@dataclass(frozen=True)
class FormulaRecord:
    domain: str
    family: str
    n: int
    route: str
    planner: str
    compile_seconds: float | None
    actions: int | None
    fluents: int | None
    plan_seconds: float | None
    status: str
    length: int | None
    message: str = ""
    search_seconds: float | None = None
    """Fast Downward's own ``Search time`` (``pddl_goals.search_seconds_of``): what the
    targets compare, since ``plan_seconds`` also holds the process start and the
    translator, 0.4–0.5 s on every call here whatever the encoding."""


def _atoms(domain: str) -> list[str]:
    if domain == "room":
        return [f"At({r})" for r in ROOMS]
    blocks = ("red", "blue", "green", "yellow")
    return [f"On({a},{b})" for a in blocks for b in blocks if a != b]


def _sequence(atoms: Sequence[str]) -> str:
    text = f"F {atoms[-1]}"
    for atom in reversed(atoms[:-1]):
        text = f"F({atom} & {text})"
    return text


def formula_text(family: str, n: int, atoms: Sequence[str]) -> str:
    """The family's instruction over ``n`` atom occurrences drawn in turn from ``atoms``."""
    if n < 2:
        raise InputError(f"n = {n}: a family needs 2 atoms or more")
    # each pass over the atoms starts one further on, so that groups (the mixed family's
    # fours, the recursive family's pairs) repeated past the atoms are new groups, not
    # copies the formula's simplification would merge
    drawn = [atoms[(i + i // len(atoms)) % len(atoms)] for i in range(n)]
    if family == "sequential":
        return _sequence(drawn)
    if family == "or_sequences":
        half = n // 2
        return f"{_sequence(drawn[:half])} | {_sequence(drawn[half:])}"
    if family == "recursive":
        steps = [f"({drawn[i]} | {drawn[i + 1]})" for i in range(0, n - 1, 2)]
        return _sequence(steps)
    if family == "conjunctions":
        return " & ".join(f"F {a}" for a in drawn)
    if family == "mixed":
        if n < 4:
            return f"!{drawn[0]} U {drawn[1]}"
        groups = [drawn[i:i + 4] for i in range(0, n - 3, 4)]
        return " & ".join(f"(!{a} U {b}) & F({c} & F {d})" for a, b, c, d in groups)
    raise InputError(f"unknown family {family!r}; use one of {', '.join(FAMILIES)}")


def instance(domain: str, seed: int = 0, model: Any = None) -> pddl_goals.Instance:
    """The learned model's problem (``model``, or the one learned with ``seed``) as PDDL
    texts, read back by UP."""
    from ltl2pddl.app import domains
    from ltl2pddl.app.bench import pddl_goals
    from ltl2pddl.io.pddl_writer import model_to_up_problem

    if domain == "room":
        from skills.room import RoomWorld

        world: Any = RoomWorld()
        model = model or domains.room_model(seed=seed)
    elif domain == "blocks":
        from skills.blocks import BlocksWorld

        world = BlocksWorld()
        model = model or domains.symbolic_blocks_model(seed=seed)
    else:
        raise InputError(f"unknown domain {domain!r}; use one of {', '.join(DOMAINS)}")
    init = world.reset(seed=seed)
    exported = model_to_up_problem(model, world.universe, init, ())
    domain_text, problem_text = exported.domain_pddl, exported.problem_pddl
    problem = pddl_goals._read(domain_text, problem_text, f"{domain} (learned)")
    return pddl_goals.Instance(domain, domain, problem, domain_text, problem_text)


def tasks(inst: pddl_goals.Instance, families: Sequence[str], sizes: Sequence[int]
          ) -> list[tuple[int, pddl_goals.GoalTask]]:
    from ltl2pddl.app.bench import pddl_goals
    from ltl2pddl.io.pddl_reader import universe_from_up
    from ltl2pddl.ltl import parse_formula

    universe = universe_from_up(inst.problem)
    out = []
    for family in families:
        for n in sizes:
            text = formula_text(family, n, [a.lower() for a in _atoms(inst.domain)])
            formula = parse_formula(text, universe)
            out.append((n, pddl_goals.GoalTask(inst, family, text, inst.problem, formula)))
    return out


def run_task(n: int, task: pddl_goals.GoalTask, timeout: float, python: Path | None,
             progress: Callable[[FormulaRecord], None] | None = None) -> list[FormulaRecord]:
    from ltl2pddl.app.bench import pddl_goals

    rows: list[pddl_goals.GoalRecord] = []
    products = []
    for encoding in ENCODINGS:
        if encoding == "parallel" and task.family != "conjunctions":
            continue
        found, product = pddl_goals.ours_each(task, encoding, timeout, PLANNERS)
        rows += found
        products.append(product)
    if python is not None:
        checker = pddl_goals._checker(task, products, timeout)
        searches = (pddl_goals.P4P_SATISFICING, (pddl_goals.P4P_PLANNER, pddl_goals.P4P_SEARCH))
        rows += pddl_goals.plan4past_each(task, checker, python, timeout, searches)
    records = [FormulaRecord(task.instance.domain, task.family, n, r.route, r.planner,
                             r.compile_seconds, r.actions, r.fluents, r.plan_seconds,
                             r.status, r.length, r.message, r.search_seconds) for r in rows]
    for record in records:
        if progress is not None:
            progress(record)
    return records


def disagreements(records: Sequence[FormulaRecord]) -> list[str]:
    """Tasks whose optimal routes found plans of different lengths."""
    from ltl2pddl.app.bench import pddl_goals

    optimal = {"fast-downward-opt", pddl_goals.P4P_PLANNER}
    lengths: dict[tuple[str, str, int], set[int]] = {}
    for r in records:
        if r.planner in optimal and r.status == "solved" and r.length is not None:
            lengths.setdefault((r.domain, r.family, r.n), set()).add(r.length)
    return [f"{d} {f} n={n}: lengths {sorted(v)}" for (d, f, n), v in lengths.items()
            if len(v) > 1]


def failures(records: Sequence[FormulaRecord]) -> list[FormulaRecord]:
    """Rows that are wrong, not just slow: an invalid plan, an error."""
    return [r for r in records if r.status in ("invalid", "error", "unchecked")]


def _cell(value: float | int | None, digits: int = 2) -> str:
    if value is None:
        return "–"
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def table(records: Sequence[FormulaRecord]) -> str:
    lines = ["| domain | family | n | route | planner | compile s | actions / fluents | "
             "plan s | search s | status | length | note |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        size = (f"{r.actions} / {r.fluents}" if r.actions is not None else "–")
        note = r.message.replace("|", "/") if r.status != "solved" or r.message else ""
        lines.append(f"| {r.domain} | {r.family} | {r.n} | {r.route} | {r.planner} | "
                     f"{_cell(r.compile_seconds, 3)} | {size} | {_cell(r.plan_seconds)} | "
                     f"{_cell(r.search_seconds)} | {r.status} | {_cell(r.length)} | {note} |")
    return "\n".join(lines)


SUMMARY_ROUTES = ("ours-linear", "ours-auto", "ours-single", "ours-parallel", "plan4past")


def summary(records: Sequence[FormulaRecord], planner: str = "fast-downward") -> str:
    """One row per task: each route's compile, plan and search seconds with ``planner``,
    or its status where it did not solve."""
    routes = [r for r in SUMMARY_ROUTES if any(x.route == r for x in records)]
    lines = ["| domain | family | n | " + " | ".join(f"{r}: compile / plan / search s"
                                                    for r in routes)
             + " |", "|---|---|---|" + "---|" * len(routes)]
    keys = list(dict.fromkeys((r.domain, r.family, r.n) for r in records))
    found = {(r.domain, r.family, r.n, r.route): r for r in records if r.planner == planner}
    for key in keys:
        cells = []
        for route in routes:
            r = found.get((*key, route))
            if r is None:
                cells.append("")
            elif r.status == "solved":
                cells.append(f"{_cell(r.compile_seconds, 3)} / {_cell(r.plan_seconds)} / "
                             f"{_cell(r.search_seconds)}")
            else:
                cells.append(f"{_cell(r.compile_seconds, 3)} / {r.status}")
        lines.append(f"| {key[0]} | {key[1]} | {key[2]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


TIE_SECONDS = 0.01
"""Search times closer than this count as equal: Fast Downward prints them to the
millisecond, and on tasks that take milliseconds the order of two runs is noise."""


def _search(r: FormulaRecord) -> float | None:
    return r.search_seconds if r.search_seconds is not None else r.plan_seconds


def targets(records: Sequence[FormulaRecord]) -> list[str]:
    """Issue 27's targets, each with what was measured: the compile time of ``linear``
    and ``auto``, and their search time (Fast Downward's own, ``search_seconds``) against
    plan4past's with the same planner and against the single automaton's."""
    out = []
    for route in ("ours-linear", "ours-auto"):
        for n, limit in ((16, 0.05), (64, 1.0)):
            rows = [r for r in records if r.route == route and r.n == n
                    and r.compile_seconds is not None]
            if rows:
                top = max(rows, key=lambda r: r.compile_seconds or 0.0)
                verdict = "met" if (top.compile_seconds or 0.0) <= limit else "NOT met"
                out.append(f"{route}: compile ≤ {limit:g} s at n = {n}, every family: worst "
                           f"{top.compile_seconds:.3f} s ({top.domain} {top.family}), "
                           f"{verdict}")
        out.append(_compared(records, route, "plan4past", 1.0, "plan4past's (LAMA both)",
                             planners=("fast-downward",)))
        out.append(_compared(records, route, "ours-single", 2.0,
                             "2x the single automaton's where it solved",
                             planners=PLANNERS))
    return [line for line in out if line]


def _compared(records: Sequence[FormulaRecord], route: str, other: str, factor: float,
              what: str, planners: Sequence[str]) -> str:
    """``route``'s search time against ``other``'s times ``factor`` on every task both
    ran with the same planner where ``other`` solved; the tasks beyond it named."""
    ref = {(r.domain, r.family, r.n, r.planner): r for r in records
           if r.route == other and r.status == "solved" and _search(r) is not None}
    beyond, compared = [], 0
    for r in records:
        peer = ref.get((r.domain, r.family, r.n, r.planner))
        if r.route != route or r.planner not in planners or peer is None:
            continue
        compared += 1
        mine, theirs = _search(r), _search(peer)
        assert theirs is not None
        if r.status != "solved" or mine is None or mine > factor * theirs + TIE_SECONDS:
            beyond.append(f"{r.domain} {r.family} n={r.n} {r.planner} "
                          f"({_cell(mine, 3) if r.status == 'solved' else r.status} "
                          f"against {theirs:.3f} s)")
    if not compared:
        return ""
    verdict = "met" if not beyond else "NOT met"
    return (f"{route}: search time ≤ {what}: {compared - len(beyond)} of {compared} tasks, "
            f"{verdict}" + (f"; beyond: {', '.join(beyond[:10])}"
                            + (f" and {len(beyond) - 10} more" if len(beyond) > 10 else "")
                            if beyond else ""))


def write_csv(records: Sequence[FormulaRecord], path: Path) -> None:
    from ltl2pddl.io.files import atomic_write_text

    buffer = io.StringIO()
    fields = list(FormulaRecord.__dataclass_fields__)
    writer = csv.DictWriter(buffer, fields, lineterminator="\n")
    writer.writeheader()
    for r in records:
        writer.writerow(asdict(r))
    atomic_write_text(path, buffer.getvalue(), overwrite=True)


def plot(records: Sequence[FormulaRecord], path: Path, domain: str = "room") -> None:
    """Compile and plan seconds (LAMA) against n, one column per family, log scales."""
    import matplotlib

    from ltl2pddl.app.bench import pddl_goals

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = [f for f in FAMILIES if any(r.family == f and r.domain == domain
                                           for r in records)]
    fig, axes = plt.subplots(2, len(families), figsize=(3.2 * len(families), 5.6),
                             squeeze=False, sharex=True)
    routes = sorted({r.route for r in records})
    colour = {route: f"C{i}" for i, route in enumerate(routes)}  # one per route, all panels
    for col, family in enumerate(families):
        for row, field in enumerate(("compile_seconds", "plan_seconds")):
            ax = axes[row][col]
            for route in routes:
                pts = sorted((r.n, getattr(r, field)) for r in records
                             if r.domain == domain and r.family == family and r.route == route
                             and r.planner in ("fast-downward", pddl_goals.P4P_SATISFICING[0])
                             and getattr(r, field) is not None
                             and (field == "compile_seconds" or r.status == "solved"))
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=route,
                            color=colour[route])
            ax.set_xscale("log", base=2)
            ax.set_yscale("log")
            if row == 0:
                ax.set_title(family)
            if col == 0:
                ax.set_ylabel("compile s" if row == 0 else "plan s (LAMA, solved)")
            if row == 1:
                ax.set_xlabel("atoms n")
    handles: dict[str, Any] = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    fig.legend(list(handles.values()), list(handles), loc="upper right", fontsize=8)
    fig.suptitle(f"bench formulas: {domain} (LAMA; plan4past's own output)")
    fig.tight_layout(rect=(0, 0, 0.93, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ["DOMAINS", "ENCODINGS", "FAMILIES", "FormulaRecord", "SIZES", "disagreements",
           "failures", "formula_text", "instance", "plot", "run_task", "summary", "table",
           "targets",
           "tasks", "write_csv"]


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench formulas`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "formulas", "instructions as they grow: families x n atoms "
                "(2 ... 64) on Room and blocks, every encoding and plan4past, LAMA "
                "and an optimal planner, every plan checked: formulas.{md,csv} and a "
                "plot per domain", _main)
    p.add_argument("--families", nargs="+", choices=FAMILIES, default=None,
                   help="default: all")
    p.add_argument("--sizes", type=arguments.int_list(2, 256), default=None,
                   help="atoms per instruction, comma-separated (default "
                   f"{','.join(map(str, SIZES))}; quick "
                   f"{','.join(map(str, QUICK_SIZES))})")
    p.add_argument("--domains", nargs="+", choices=DOMAINS, default=None,
                   help="default: both (quick: room)")
    p.add_argument("--no-plan4past", action="store_true",
                   help="leave out plan4past (no venv is built)")
    bench_timeout_argument(p, "seconds per compilation and per planner call")


def _main(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench.plan4past_peer import ensure_venv

    out = common.out_dir(args)
    domains = args.domains or (("room",) if args.quick else DOMAINS)
    names = ("formulas.md", "formulas.csv", *(f"formulas_{d}.png" for d in domains))
    arguments.refuse_existing(out, names, args.force)
    for planner in PLANNERS:
        registry.require(planner)
    timeout = common.timeout(args)
    sizes = args.sizes or (QUICK_SIZES if args.quick else SIZES)
    families = args.families or FAMILIES
    python = None if args.no_plan4past else ensure_venv(out)
    started = time.perf_counter()
    records: list[FormulaRecord] = []
    for domain in domains:
        print(f"{domain}: learning the model and exporting its problem", flush=True)
        for n, task in tasks(instance(domain, args.seed), families, sizes):
            print(f"{domain} {task.family} n={n}: {task.text[:90]}", flush=True)
            records += run_task(n, task, timeout, python, lambda r: print(
                f"    {r.route:14} {r.planner:28} {r.status:11} compile "
                f"{_cell(r.compile_seconds, 3)} s, plan "
                f"{_cell(r.plan_seconds)} s (search "
                f"{_cell(r.search_seconds, 3)} s), length "
                f"{_cell(r.length)}", flush=True))
    minutes = (time.perf_counter() - started) / 60
    goals = targets(records)
    disagree = disagreements(records)
    text = "\n".join([
        f"# bench formulas ({'quick' if args.quick else 'full'}, seed {args.seed})", "",
        f"Families {', '.join(families)}; n = {', '.join(map(str, sizes))}; domains "
        f"{', '.join(domains)}; {timeout:g} s per compilation and per planner call; "
        f"{minutes:.1f} min in all. plan4past: "
        f"{'left out' if python is None else f'0.1.0 in its venv ({python})'}.", "",
        "## Targets", "", *(f"- {t}" for t in goals), "",
        "Compile s: the instruction into the problem (ours in process; plan4past's own "
        "work, in its venv). Plan s: the whole planner call, its process, Fast Downward's "
        "translator and search. Search s: the search alone, as Fast Downward prints it, "
        f"which the targets compare (ties within {TIE_SECONDS:g} s).", "",
        "## Agreement", "",
        "- optimal lengths: " + ("all routes agree" if not disagree
                                 else "; ".join(disagree)), "",
        "## LAMA, each route", "", summary(records), "",
        "## All rows", "", table(records), ""])
    atomic_write_text(out / names[0], text, overwrite=True)
    write_csv(records, out / names[1])
    for domain in domains:
        plot(records, out / f"formulas_{domain}.png", domain)
    print("\n".join(["", *goals, f"optimal lengths: {disagree or 'all agree'}",
                     f"wrote {', '.join(str(out / n) for n in names)}"]))
    return 1 if failures(records) or disagree else 0
