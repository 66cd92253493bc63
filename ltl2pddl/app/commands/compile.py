"""``ltl2pddl compile``: the product of a PDDL problem (or a learned model) and an instruction
as PDDL files for any planner."""

from __future__ import annotations

import argparse
from typing import Any

from ltl2pddl.app import pddl_commands
from ltl2pddl.app.options import (
    add_instruction_options,
    add_pddl_input,
    seed_argument,
    semantics_and_encoding,
)
from ltl2pddl.app.worlds import model_files


def _compile_command(args: argparse.Namespace) -> int:
    return pddl_commands.compile_command(args, model_files)


def add_parser(sub: Any) -> None:
    parser = sub.add_parser(
        "compile", help="write the product of a PDDL problem (or a learned model) and an "
        "instruction as PDDL, for any planner; map-plan reads the plans back")
    add_pddl_input(parser, "model.json written by `learn` (exported in its world, as solve does)")
    parser.add_argument("--formula", default=None,
                        help="LTL over the problem's atoms, e.g. 'F(at(p1,l2) & F at(p2,l1))' "
                        "(optional when the problem has PDDL3 constraints)")
    semantics_and_encoding(parser)
    add_instruction_options(parser)
    parser.add_argument("--domain", default=None,
                        help="with --model: world (default: the model's)")
    parser.add_argument("--layout", default=None,
                        help="with --model: layout (default: the model's)")
    seed_argument(parser, "with --model: seed of the start state")
    parser.add_argument("--out", required=True, help="folder for the compiled files")
    parser.add_argument("--force", action="store_true", help="replace existing files")
    parser.set_defaults(func=_compile_command)
