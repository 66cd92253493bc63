"""The paper's blocks learning experiment in PyBullet: K=100 trajectories executed by the skills.

    python examples/learn_blocks_pybullet.py [--trajectories 100] [--workers 2] [--force]

The same as ``ltl2pddl bench blocks-learning`` (``ltl2pddl.app.bench.blocks_learning``),
which takes the same options. Writes out/blocks-pybullet/model.json (the model
``ltl2pddl run --domain blocks`` and ``examples/blocks_tasks.py`` load) and dataset.jsonl
beside it; an existing model is only replaced with ``--force``.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "blocks-learning", *sys.argv[1:]]))
