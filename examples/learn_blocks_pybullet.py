"""The paper's blocks learning experiment in PyBullet: K=100 trajectories executed by the skills.

    python examples/learn_blocks_pybullet.py [--trajectories 100] [--workers 2] [--force]

Collects K random trajectories of at most 100 operators with the Panda's skills
(learned controller by default) in parallel processes, learns the rules, and checks
them three ways:

* exact-successor accuracy on 500 held-out transitions from other random starts;
* equivalence with the true semantics: every labelled state of 4 blocks times every
  grounding, against ``skills.blocks.symbolic_world.blocks_successor``;
* the rules printed in the paper's notation.

Writes out/blocks-pybullet/model.json (the model ``ltl2pddl run --domain blocks`` and
``examples/blocks_tasks.py`` load) and dataset.json beside it.
"""

from __future__ import annotations

import argparse
import functools
import time
from pathlib import Path

from learners import learn_model
from ltl2pddl.app.domains import bullet_blocks_world
from ltl2pddl.data.collect import collect_parallel
from ltl2pddl.io.files import RefusingToOverwrite
from skills.blocks.symbolic_world import disagreements

HELD_OUT = 500


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trajectories", type=int, default=100)
    parser.add_argument("--max-steps", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--controller", choices=("learned", "ik"), default="learned")
    parser.add_argument("--out", default="out/blocks-pybullet")
    parser.add_argument("--force", action="store_true", help="replace an existing model")
    args = parser.parse_args()
    out = Path(args.out)
    if (out / "model.json").exists() and not args.force:
        raise RefusingToOverwrite(f"{out}/model.json exists; pass --force to replace it")
    make_world = functools.partial(bullet_blocks_world, "4", controller=args.controller)

    started = time.perf_counter()
    data = collect_parallel(make_world, args.trajectories, args.max_steps, seed=args.seed,
                            workers=args.workers, progress=True, description="training data")
    collect_s = time.perf_counter() - started
    failed = data.metadata["failed_steps"]
    print(f"{len(data)} transitions ({failed} failed operators) from {args.trajectories} "
          f"trajectories in {collect_s:.0f} s with {args.workers} workers")
    held = collect_parallel(make_world, 10, args.max_steps, seed=10_000 + args.seed,
                            workers=args.workers, progress=True, description="held-out data")
    test = held.transitions[:HELD_OUT]

    model = learn_model(data, seed=args.seed, progress=False)
    model.metadata["world"] = {"domain": "blocks-pybullet", "layout": "4", "seed": args.seed}
    accuracy = model.accuracy(test, data.universe)
    hits = round(accuracy * len(test))
    checked, wrong = disagreements(model, 4)
    print(f"\nlearned {len(model.operators)} rules in {model.metadata['learning_seconds']:.1f} s:")
    print("  " + model.format_rules().replace("\n", "\n  "))
    print(f"\nheld-out: {hits}/{len(test)} exact successors ({100 * accuracy:.1f}%), "
          f"{sum(not t.changed for t in test)} of them failed operators")
    print(f"true semantics: {checked - len(wrong)}/{checked} (state, grounding) pairs agree "
          f"over all labelled states of 4 blocks"
          + ("" if not wrong else f"; first disagreement: {wrong[0][1]} in "
             f"{sorted(map(str, wrong[0][0]))}"))
    data.save(out / "dataset.json", overwrite=args.force)
    model.save(out / "model.json", overwrite=args.force)
    print(f"wrote {out}/model.json and {out}/dataset.json")
    return 0 if accuracy >= 0.99 and not wrong else 1


if __name__ == "__main__":
    raise SystemExit(main())
