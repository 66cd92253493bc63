"""The paper's experiments: Q-learning and QRM against learned rules + planning.

    python examples/paper_experiments.py [--quick] [--domains room reacher blocks] ...

The same as ``ltl2pddl experiments`` (``ltl2pddl.app.experiments``), which takes the same
options. It is a resumable sweep of independent jobs: interrupt it (Ctrl-C) and run the
same command again to go on where it stopped. It writes the CSVs, ``summary.md`` (the
operators each method needs to 90% success) and one figure per domain into
``out/experiments``; ``--quick`` is a check that every part runs, not a measurement.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiments", *sys.argv[1:]]))
