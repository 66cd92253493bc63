"""``ltl2pddl bench startup``: how fast the command line answers a mistake.

A user who mistypes a predicate wants the answer before they have looked away: the
arguments, the model file and the formula's vocabulary are checked before torch, PyBullet,
Stable-Baselines3 or unified-planning are imported (``commands/solve.py``). Each case is a
fresh ``python -m ltl2pddl.app.cli`` process, timed from start to exit (the interpreter's own
start included), the median of ``repeats`` runs; the figures are printed and written to
``startup.md``. The target is the issue's: a typo answered in under 0.5 s on a quiet machine.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.errors import EngineError
from ltl2pddl.io.files import atomic_write_text

OUTPUT = "startup.md"
TARGET_SECONDS = 0.5


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench startup`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "startup", "how fast the command line answers: --help, a typo in a "
                "formula, an unknown planner (fresh processes, median of 5; quick 2): "
                "startup.md", _main)
    p.add_argument("--repeats", type=arguments.int_range(1, 100), default=None)


def _main(args: argparse.Namespace) -> int:
    out = common.out_dir(args)
    repeats = args.repeats or (2 if args.quick else 5)
    return run(out, repeats, args.force)


def run(out: Path, repeats: int = 5, force: bool = False) -> int:
    """Time each case; 0 when the typo is answered within ``TARGET_SECONDS``."""
    from ltl2pddl.app.domains import room_model
    from ltl2pddl.io.model_file import save_model

    target = out / OUTPUT
    arguments.refuse_existing(out, (OUTPUT,), force)
    with tempfile.TemporaryDirectory() as folder:
        model = save_model(room_model(trajectories=20), Path(folder) / "model.json")
        cases = [
            ("ltl2pddl --help", ["--help"], 0),
            ("a typo in --formula (Visted)", ["solve", "--model", str(model), "--formula",
                                               "F Visted(r3)"], 2),
            ("an unknown planner", ["solve", "--model", str(model), "--formula", "F At(r3)",
                                    "--planner", "lama9000"], 2),
        ]
        rows = [(name, _median(argv, code, repeats)) for name, argv, code in cases]
    lines = ["| case | median s (fresh process) |", "|---|---|"]
    lines += [f"| {name} | {seconds:.2f} |" for name, seconds in rows]
    typo = rows[1][1]
    verdict = (f"a typo answered in {typo:.2f} s: "
               + ("within" if typo <= TARGET_SECONDS else "over") + f" {TARGET_SECONDS} s")
    text = "\n".join([f"# Start-up ({repeats} runs each)", "", *lines, "", verdict])
    print(text)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, text + "\n", overwrite=force)
    return 0 if typo <= TARGET_SECONDS else 1


def _median(argv: list[str], code: int, repeats: int) -> float:
    """Seconds from start to exit of ``ltl2pddl ARGV``; the exit code must be ``code``."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "ltl2pddl.app.cli", *argv],
                              capture_output=True, text=True, check=False)
        times.append(time.perf_counter() - started)
        if done.returncode != code:
            raise EngineError(f"ltl2pddl {' '.join(argv)} exited {done.returncode}, not "
                               f"{code}: {done.stderr.strip()[-300:]}")
    return statistics.median(times)
