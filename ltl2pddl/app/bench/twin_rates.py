"""How often the Panda's skills fail where the true semantics says they succeed.

The blocks twin of the experiments (``skills.common.twin.FailingSkills`` over
``BlocksWorld``) stands in for PyBullet at the failure rate of each operator measured
here. ``bench skills`` tries each operator from fresh random configurations; the
experiments execute long walks instead, where one skill's end pose is the next one's
start. So this benchmark measures in walks: random trajectories over the operators
whose precondition holds in the labels (every step executes in physics), each outcome
compared with ``blocks_successor``, the true semantics on labels:

* *failed*: the precondition held and the labels did not become the successor (the skill
  was rolled back);
* *wrong*: the skill reported success with labels other than the successor (the twin
  would then be the wrong semantics, not a noisy one; none is expected, and the
  benchmark exits 1 on one).

Each trajectory is a job with its own seed, so the counts do not depend on the workers.
Writes ``twin_rates.md`` and ``twin_rates.json`` (per operator: executed, failed, the
rate and its 95% Clopper-Pearson interval).
"""

from __future__ import annotations

import argparse
import json
import math
import random
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import JobOptions
from ltl2pddl.app.options import COUNT, WORKERS, backend_argument, quiet_argument
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

OUTPUT = "twin_rates.md"
OPERATORS = ("Pick", "Place", "PutOnTable")


@dataclass(frozen=True)
class TwinRatesOptions(JobOptions):
    trajectories: int = 60
    max_steps: int = 50
    """Operators per trajectory (each one a physics rollout)."""
    blocks: int = 4
    controller: str = "learned"
    workers: int = 2


QUICK = TwinRatesOptions(trajectories=2, max_steps=10)


@dataclass(frozen=True)
class WalkCounts:
    """One trajectory's outcomes, per operator name."""

    executed: Mapping[str, int]
    failed: Mapping[str, int]
    wrong: Mapping[str, int]


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact binomial interval: with 0 failures seen the rate is bounded, not zero.
    Each bound solves its binomial tail equation by bisection (no SciPy needed)."""
    if n == 0:
        return 0.0, 1.0
    tail = (1 - confidence) / 2
    low = 0.0 if k == 0 else _solve(lambda p: _at_least(k, n, p) - tail)
    high = 1.0 if k == n else _solve(lambda p: tail - _at_most(k, n, p))
    return low, high


def _at_most(k: int, n: int, p: float) -> float:
    """P(X <= k) for X ~ Binomial(n, p), summed in log space (n is thousands)."""
    if p <= 0.0:
        return 1.0
    if p >= 1.0:
        return 1.0 if k >= n else 0.0
    logs = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1)
            + i * math.log(p) + (n - i) * math.log1p(-p) for i in range(k + 1)]
    top = max(logs)
    return min(1.0, math.exp(top) * sum(math.exp(x - top) for x in logs))


def _at_least(k: int, n: int, p: float) -> float:
    return 1.0 - _at_most(k - 1, n, p) if k > 0 else 1.0


def _solve(increasing: Callable[[float], float]) -> float:
    """The root in [0, 1] of a function that grows with p."""
    low, high = 0.0, 1.0
    for _ in range(100):
        mid = (low + high) / 2
        if increasing(mid) < 0:
            low = mid
        else:
            high = mid
    return (low + high) / 2


def walk(world: Any, seed: int, steps: int) -> WalkCounts:
    """A random walk of ``steps`` applicable operators from ``world.reset(seed)``."""
    from skills.blocks.symbolic_world import blocks_successor

    rng = random.Random(f"twin-rates:{seed}")
    executed = dict.fromkeys(OPERATORS, 0)
    failed = dict.fromkeys(OPERATORS, 0)
    wrong = dict.fromkeys(OPERATORS, 0)
    world.reset(seed)
    for _ in range(steps):
        actions = world.local_actions()
        action = actions[rng.randrange(len(actions))]
        before = world.labels()
        expected = blocks_successor(before, action)
        if expected is None:  # local_actions offers only applicable operators
            raise InputError(f"{action} offered in a state where it is not applicable")
        result = world.execute(action)
        executed[action.operator] += 1
        if not result.success:
            failed[action.operator] += 1
        elif result.state != expected:
            wrong[action.operator] += 1
    return WalkCounts(executed, failed, wrong)


class _World:
    """A worker's simulator, built once and reset by every walk from its own seed."""

    def __init__(self) -> None:
        self.world: Any = None
        self.key: tuple[int, str] | None = None

    def get(self, options: TwinRatesOptions) -> Any:
        from skills.blocks.pybullet_world import BulletBlocksWorld

        key = (options.blocks, options.controller)
        if self.world is None or self.key != key:
            if self.world is not None:
                self.world.close()
            self.world = BulletBlocksWorld(options.blocks, controller=options.controller)
            self.key = key
        return self.world

    def close(self) -> None:
        if self.world is not None:
            self.world.close()


def _walk_job(worlds: _World, job: tuple[int, TwinRatesOptions]) -> WalkCounts:
    seed, options = job
    return walk(worlds.get(options), seed, options.max_steps)


def table(totals: Mapping[str, Mapping[str, int]]) -> str:
    lines = ["| operator | executed | failed | rate | 95% interval | wrong outcome |",
             "|---|---|---|---|---|---|"]
    for op in (*OPERATORS, "all"):
        n, k, w = (totals[key][op] for key in ("executed", "failed", "wrong"))
        low, high = clopper_pearson(k, n)
        lines.append(f"| {op} | {n} | {k} | {k / max(n, 1):.4f} | "
                     f"{low:.4f}–{high:.4f} | {w} |")
    return "\n".join(lines)


def run(options: TwinRatesOptions = TwinRatesOptions()) -> int:
    """Walk, print and write the rates; exit 1 if a skill ever reported a wrong outcome."""
    from tqdm import tqdm

    from ltl2pddl.backends import JobsFailed, backend

    if options.trajectories < 1 or options.max_steps < 1:
        raise InputError("--trajectories and --max-steps must be at least 1")
    target = options.out / OUTPUT
    if target.exists() and not options.force:
        raise RefusingToOverwrite(f"{target} already exists; pass --force to replace it")
    jobs = [(options.seed + i, options) for i in range(options.trajectories)]
    walks: dict[int, WalkCounts] = {}
    failures = []
    bar = tqdm(total=len(jobs), desc="walks", unit="walk", disable=not options.progress)
    for outcome in backend(options.backend, options.workers).run(_walk_job, jobs,
                                                                  setup=_World):
        if outcome.value is None:
            failures.append((f"walk seed {jobs[outcome.index][0]}", outcome))
        else:
            walks[outcome.index] = outcome.value
        bar.update()
    bar.close()
    if failures:
        raise JobsFailed(failures, len(jobs))
    totals: dict[str, dict[str, int]] = {}
    for key in ("executed", "failed", "wrong"):
        per = {op: sum(getattr(walks[i], key)[op] for i in sorted(walks)) for op in OPERATORS}
        totals[key] = {**per, "all": sum(per.values())}
    text = (f"{options.trajectories} random walks of {options.max_steps} applicable "
            f"operators, {options.blocks} cubes, {options.controller} skills, seeds "
            f"{options.seed}..{options.seed + options.trajectories - 1}:\n\n" + table(totals))
    print("\n" + text)
    options.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, text + "\n", overwrite=options.force)
    record = {"options": {k: str(v) if isinstance(v, Path) else v
                          for k, v in asdict(options).items()},
              "totals": totals,
              "rates": {op: totals["failed"][op] / max(totals["executed"][op], 1)
                        for op in OPERATORS}}
    atomic_write_text(target.with_suffix(".json"), json.dumps(record, indent=1) + "\n",
                      overwrite=options.force)
    print(f"\nwrote {target} and {target.with_suffix('.json')}")
    return 1 if totals["wrong"]["all"] else 0


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench twin-rates`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "twin-rates", "how often the Panda's skills fail in random "
                "walks in PyBullet where the true semantics says they succeed: the "
                "blocks twin's failure rates (twin_rates.md, twin_rates.json)",
                _main)
    p.add_argument("--trajectories", type=COUNT, default=None,
                   help="random walks, one job each (default 60, quick 2)")
    p.add_argument("--max-steps", type=COUNT, default=None,
                   help="applicable operators per walk (default 50, quick 10)")
    p.add_argument("--blocks", type=arguments.int_range(3, 6), default=None,
                   help="cubes, 3..6 (default 4)")
    p.add_argument("--controller", choices=("learned", "ik"), default=None)
    p.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    backend_argument(p)
    quiet_argument(p)


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, TwinRatesOptions(), QUICK))
