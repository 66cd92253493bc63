"""Every ``--help`` text of the command line, for the test that holds them to the texts saved
before the commands moved into ``ltl2pddl/app/commands/`` (issue 30): a move must not
change an option. Run ``python -m tests.cli_help DIR`` to write them (the saved ones live in
``tests/data/cli_help/``)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

WIDTH = "100"
"""argparse wraps to the terminal's width (``COLUMNS``): one width for every machine."""


def help_texts() -> dict[str, str]:
    """``{"ltl2pddl bench adapt": text, ...}`` for the main parser and every subcommand
    (``COLUMNS`` set while they are formatted, then as it was: other tests share the
    process)."""
    from ltl2pddl.app.cli import build_parser

    texts: dict[str, str] = {}

    def visit(parser: argparse.ArgumentParser) -> None:
        texts[parser.prog] = parser.format_help()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for child in action.choices.values():
                    visit(child)

    before = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH
    try:
        visit(build_parser())
    finally:
        if before is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = before
    return texts


def file_name(prog: str) -> str:
    return prog.replace(" ", "_") + ".txt"


if __name__ == "__main__":
    target = Path(sys.argv[1])
    target.mkdir(parents=True, exist_ok=True)
    for prog, text in help_texts().items():
        (target / file_name(prog)).write_text(text, encoding="utf-8")
    print(f"wrote {len(help_texts())} help texts to {target}")
