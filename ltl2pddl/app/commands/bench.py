"""``ltl2pddl bench <what>``: one subcommand per benchmark. Each module of
``ltl2pddl/app/bench/`` that defines ``add_parser(what, command)`` declares its own
subcommand there, its options and its handler; this module only gives them the parser every
benchmark starts from, so adding a benchmark touches one file. The modules are imported to
build the parser, so they keep their heavy imports (unified-planning, torch, PyBullet) inside
their functions: ``ltl2pddl --help`` and a typo stay fast (tests/test_layout.py checks)."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from collections.abc import Callable
from types import ModuleType
from typing import Any

from ltl2pddl.app import bench as bench_package
from ltl2pddl.app.bench.common import BENCH_OUT
from ltl2pddl.app.options import seed_argument


def benchmark_modules() -> list[ModuleType]:
    """The modules of ``ltl2pddl/app/bench/`` that declare a subcommand, by name."""
    found = []
    for info in sorted(pkgutil.iter_modules(bench_package.__path__), key=lambda i: i.name):
        module = importlib.import_module(f"{bench_package.__name__}.{info.name}")
        if callable(getattr(module, "add_parser", None)):
            found.append(module)
    return found


def add_parser(sub: Any, benchmarks: bool = True) -> None:
    """``ltl2pddl bench <what>``: one sub-command per benchmark, each with the options it
    uses, and ``--quick`` (a small variant, a few minutes at most), ``--out``, ``--seed``
    and ``--force`` for all. ``benchmarks=False``: ``bench`` alone, for a command line that
    runs another command (its one-line help is all ``ltl2pddl --help`` shows)."""
    bench = sub.add_parser("bench", help="benchmarks: planners, learning, skills, engines",
                           description="Benchmarks; each prints its figures and writes its "
                           "table(s) into --out. --quick runs a small variant.")
    if not benchmarks:
        return
    what = bench.add_subparsers(dest="what", required=True, metavar="what")
    for module in benchmark_modules():
        module.add_parser(what, _bench_command)


def _bench_command(what: Any, name: str, help: str, func: Callable[[argparse.Namespace], int],
                   out: str = BENCH_OUT) -> argparse.ArgumentParser:
    """One benchmark's parser, with the options every benchmark takes."""
    p: argparse.ArgumentParser = what.add_parser(name, help=help, description=help)
    p.add_argument("--quick", action="store_true",
                   help="a small, fast variant (a couple of minutes)")
    p.add_argument("--out", default=None, help=f"directory for the outputs (default: {out})")
    seed_argument(p)
    p.add_argument("--force", action="store_true", help="replace existing outputs")
    p.set_defaults(func=func)
    return p
