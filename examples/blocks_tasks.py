"""End to end in PyBullet: random LTL tasks over On atoms, planned, executed by the skills.

    python examples/blocks_tasks.py [--tasks 50] [--planner fast-downward] [--disturb 0.2]

The same as ``ltl2pddl bench blocks-tasks --force`` (``ltl2pddl.app.bench.blocks_tasks``),
which takes the same options: the tables go to ``out/bench/blocks_tasks.{md,csv}``. The
model is out/blocks-pybullet/model.json, written by examples/learn_blocks_pybullet.py;
with ``--quick`` a small one is learned there first if it is missing.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "blocks-tasks", "--force", *sys.argv[1:]]))
