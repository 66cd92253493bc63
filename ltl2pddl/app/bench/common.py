"""What every ``bench`` subcommand shares: where outputs go, the full or ``--quick`` options
with the command line's on top, the planner time limit, and the engine names checked before
any work. The parser every benchmark starts from is ``commands/bench.py``'s (only the
commands build parsers); a benchmark module declares its own subcommand with it."""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.options import BENCH_TIMEOUT, QUICK_TIMEOUT

BENCH_OUT = "out/bench"
"""The default ``--out`` of the benchmarks that do not name their own."""


@dataclass(frozen=True)
class BenchOptions:
    """What every benchmark's options hold, from ``--seed``, ``--out`` and ``--force``
    (``options`` fills them): each benchmark's options class extends it with its own."""

    seed: int = 0
    out: Path = Path(BENCH_OUT)
    force: bool = False
    """Replace the outputs of an earlier run (without it they are refused, named)."""


@dataclass(frozen=True)
class JobOptions(BenchOptions):
    """A benchmark whose trials run as jobs on a backend, with a progress bar."""

    progress: bool = True
    backend: str = "local"
    """Where the jobs run (``ltl2pddl.backends``)."""
    workers: int = 1
    """Jobs at a time."""


def options(args: argparse.Namespace, full: Any, quick: Any, **given: Any) -> Any:
    """The benchmark's full or ``--quick`` options with the command line's on top: each
    option the command line gave (not ``None``, ``False`` or ``[]``) under a field's name
    replaces that field (a list as a tuple, a path's text as a ``Path``), ``--quiet`` turns
    ``progress`` off, ``given`` (``None``: not given) names the rest; and ``--seed``,
    ``--out`` and ``--force``, which every benchmark takes."""
    base = quick if args.quick else full
    for field in dataclasses.fields(base):
        value = getattr(args, field.name, None)
        if field.name in given or field.name in ("out", "seed", "force") \
                or value is None or value is False or value == []:
            continue  # not given (a flag left off is False)
        if isinstance(value, list):
            value = tuple(value)
        elif isinstance(value, str) and "Path" in str(field.type):
            value = Path(value)
        given[field.name] = value
    if getattr(args, "quiet", False) and "progress" in {f.name for f in dataclasses.fields(base)}:
        given.setdefault("progress", False)
    out = Path(args.out) if args.out else base.out
    given.update(out=arguments.output_dir(out, "--out"), force=args.force)
    if "seed" in {f.name for f in dataclasses.fields(base)}:
        given["seed"] = args.seed
    return dataclasses.replace(base, **{k: v for k, v in given.items() if v is not None})


def out_dir(args: argparse.Namespace) -> Path:
    """``--out`` (default ``BENCH_OUT``), checked to be a folder that can be written."""
    return arguments.output_dir(args.out or BENCH_OUT, "--out")


def timeout(args: argparse.Namespace) -> float:
    """``--timeout``, or the default for a full or a ``--quick`` run."""
    if args.timeout is not None:
        return float(args.timeout)
    return QUICK_TIMEOUT if args.quick else BENCH_TIMEOUT


def check_engine_names(names: list[str] | None) -> None:
    """Every --engines name is known (a misspelt one gets the nearest), before the rules
    are learned; a known but missing engine is a row of the benchmark, not an error."""
    from ltl2pddl.engines import registry

    for name in names or ():
        registry.engine(name)
