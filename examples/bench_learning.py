"""Benchmark: learning time and accuracy on Room (K=50) and on traces of IPC domains.

    python examples/bench_learning.py [--ipc DIR] [--domains room blocks ...] [--quick]

The same as ``ltl2pddl bench learning --force`` (``ltl2pddl.app.bench.learning``), which
takes the same options: the table goes to ``out/bench/learning.md``. Without
``--ipc DIR`` (a folder of domain folders, each with domain.pddl and problem files)
only the Room rows are produced.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "learning", "--force", *sys.argv[1:]]))
