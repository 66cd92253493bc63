"""Benchmark: how often each blocks skill achieves its operator, learned policy vs IK.

    python examples/bench_skills.py [--trials 100] [--seed 0] [--policy PATH] [--quick]

The same as ``ltl2pddl bench skills --force`` (``ltl2pddl.app.bench.blocks_skills``), which
takes the same options: the table goes to ``out/bench/skills.md``.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "skills", "--force", *sys.argv[1:]]))
