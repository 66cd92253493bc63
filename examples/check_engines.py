"""Every engine on sampled Room tasks, checked against BFS over the explicit product.

    python examples/check_engines.py [--tasks 100] [--engines ...] [--timeout 60] [--quick]

The same as ``ltl2pddl bench engines --force`` (``ltl2pddl.app.bench.engines``),
which takes the same options: the summary goes to ``out/bench/engines.md`` and every
outcome to ``out/bench/engines.csv``.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "engines", "--force", *sys.argv[1:]]))
