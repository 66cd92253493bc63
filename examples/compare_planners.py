"""Every planner on the same growing instances, then our product against UP's PDDL3 route.

    python examples/compare_planners.py [--quick] [--timeout 60] [--memory-mb 4096]

The same as ``ltl2pddl bench planners`` followed by ``ltl2pddl bench routes``; the
outputs (CSV, markdown tables, PNG plot) go to ``out/bench/``.
"""

from __future__ import annotations

import sys

from ltl2pddl.app.cli import main

if __name__ == "__main__":
    extra = sys.argv[1:]
    code = main(["bench", "planners", "--force", *extra])
    sys.exit(code or main(["bench", "routes", "--force", *extra]))
