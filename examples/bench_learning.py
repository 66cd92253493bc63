"""Benchmark: learning time and accuracy on Room (K=50), on the tests' PDDL domains over K
(every learner judged from its PDDL domain), and on traces of IPC domains.

    python examples/bench_learning.py [--ipc DIR] [--domains room blocks ...] [--peers] [--quick]

The same as ``ltl2pddl bench learning --force`` (``ltl2pddl.app.bench.learning``), which
takes the same options: the Room (and IPC) rows go to ``out/bench/learning.md``, the sweep
to ``out/bench/learning-pddl.{md,csv}`` (``ltl2pddl.app.bench.pddl_learning``). Without
``--ipc DIR`` (a folder of domain folders, each with domain.pddl and problem files) there
are no IPC rows.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "learning", "--force", *sys.argv[1:]]))
