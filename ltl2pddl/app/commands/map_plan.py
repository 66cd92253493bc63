"""``ltl2pddl map-plan``: a planner's plan of ``compile``'s files read back in the original
actions, checked on the original problem and the formula."""

from __future__ import annotations

from typing import Any

from ltl2pddl.app import pddl_commands


def add_parser(sub: Any) -> None:
    parser = sub.add_parser(
        "map-plan", help="read a planner's plan of `compile`'s files back in the original "
        "actions, checked on the original problem and the formula")
    parser.add_argument("folder", metavar="DIR", help="the --out folder of `ltl2pddl compile`")
    parser.add_argument("plan", metavar="PLANFILE",
                        help="the planner's plan (Fast Downward's sas_plan format)")
    parser.add_argument("--out", default=None, metavar="FILE",
                        help="write the mapped plan here (default: print it)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out file")
    parser.set_defaults(func=pddl_commands.map_plan)
