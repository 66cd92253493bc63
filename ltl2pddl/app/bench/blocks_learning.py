"""The paper's blocks learning experiment in PyBullet: K=100 trajectories executed by the skills.

Collects K random trajectories of at most 100 operators with the Panda's skills (learned
controller by default) in parallel processes, learns the rules, and checks them three ways:

* exact-successor accuracy on 500 held-out transitions from other random starts;
* equivalence with the true semantics: every labelled state of 4 blocks times every
  grounding, against ``skills.blocks.symbolic_world.blocks_successor``;
* the rules printed in the paper's notation.

Writes ``model.json`` (the model ``ltl2pddl run --domain blocks`` and
``ltl2pddl bench blocks-tasks`` load from out/blocks-pybullet/) and ``dataset.jsonl``.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import BenchOptions
from ltl2pddl.app.options import COUNT, WORKERS, quiet_argument
from ltl2pddl.io.files import RefusingToOverwrite
from ltl2pddl.io.model_file import save_model

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.data.dataset import Dataset

OUTPUTS = ("model.json", "dataset.jsonl")
BLOCKS = 4


@dataclass(frozen=True)
class BlocksLearningOptions(BenchOptions):
    trajectories: int = 100
    max_steps: int = 100
    held_out_trajectories: int = 10
    held_out: int = 500
    """Transitions of the held-out trajectories the accuracy is measured on."""
    workers: int = 2
    controller: str = "learned"
    out: Path = Path("out/blocks-pybullet")
    progress: bool = True


QUICK = BlocksLearningOptions(trajectories=6, max_steps=30, held_out_trajectories=2,
                              held_out=60)
"""A couple of minutes on 2 cores; K = 6 short trajectories already show every rule."""


def collect(trajectories: int, max_steps: int, seed: int, workers: int = 2,
            controller: str = "learned", progress: bool = True,
            description: str = "training data") -> Dataset:
    """Random trajectories of 4 blocks executed by the skills, ``workers`` simulators."""
    from ltl2pddl.app.domains import bullet_blocks_world
    from ltl2pddl.data.collect import collect_parallel

    make_world = functools.partial(bullet_blocks_world, str(BLOCKS), controller=controller)
    return collect_parallel(make_world, trajectories, max_steps, seed=seed, workers=workers,
                            progress=progress, description=description)


def learn(data: Dataset, seed: int) -> LearnedModel:
    """The rules of ``data``, tagged with the world they hold in (``ltl2pddl run`` checks it)."""
    from learners import learn_model

    model = learn_model(data, seed=seed, progress=False)
    model.metadata["world"] = {"domain": "blocks-pybullet", "layout": str(BLOCKS), "seed": seed}
    return model


def run(options: BlocksLearningOptions = BlocksLearningOptions()) -> int:
    """Collect, learn, check, write; exit 1 unless the rules are right (99% held-out
    accuracy and no disagreement with the true semantics)."""
    from ltl2pddl.data.collect import held_out_seed
    from skills.blocks.symbolic_world import disagreements

    out = options.out
    existing = [name for name in OUTPUTS if (out / name).exists()]
    if existing and not options.force:
        raise RefusingToOverwrite(f"{out} already holds {', '.join(existing)}; "
                                  "pass --force to replace them")
    started = time.perf_counter()
    data = collect(options.trajectories, options.max_steps, options.seed, options.workers,
                   options.controller, options.progress)
    collect_s = time.perf_counter() - started
    failed = data.metadata["failed_steps"]
    print(f"{len(data)} transitions ({failed} failed operators) from {options.trajectories} "
          f"trajectories in {collect_s:.0f} s with {options.workers} workers")
    held = collect(options.held_out_trajectories, options.max_steps,
                   held_out_seed(options.seed), options.workers, options.controller,
                   options.progress, description="held-out data")
    test = held.transitions[:options.held_out]

    model = learn(data, options.seed)
    accuracy = model.accuracy(test, data.universe)
    hits = round(accuracy * len(test))
    checked, wrong = disagreements(model, BLOCKS)
    print(f"\nlearned {len(model.rules)} rules in {model.metadata['learning_seconds']:.1f} s:")
    print("  " + model.format_rules().replace("\n", "\n  "))
    print(f"\nheld-out: {hits}/{len(test)} exact successors ({100 * accuracy:.1f}%), "
          f"{sum(not t.changed for t in test)} of them failed operators")
    print(f"true semantics: {checked - len(wrong)}/{checked} (state, grounding) pairs agree "
          f"over all labelled states of {BLOCKS} blocks"
          + ("" if not wrong else f"; first disagreement: {wrong[0][1]} in "
             f"{sorted(map(str, wrong[0][0]))}"))
    data.save(out / "dataset.jsonl", overwrite=options.force)
    save_model(model, out / "model.json", overwrite=options.force)
    print(f"wrote {out}/model.json and {out}/dataset.jsonl")
    return 0 if accuracy >= 0.99 and not wrong else 1


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench blocks-learning`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "blocks-learning", "the paper's blocks learning in PyBullet "
                "(K=100, quick 6): model.json, dataset.jsonl", _main,
                out="out/blocks-pybullet")
    p.add_argument("--trajectories", type=COUNT, default=None)
    p.add_argument("--max-steps", type=COUNT, default=None)
    p.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    p.add_argument("--controller", choices=("learned", "ik"), default=None)
    quiet_argument(p)


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, BlocksLearningOptions(), QUICK))
