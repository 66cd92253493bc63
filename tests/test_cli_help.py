"""The command line's options stay as they were when the commands moved into modules of
their own (issue 30): every ``--help`` text is the one saved in ``tests/data/cli_help/``.
One text changed on purpose since: ``bench --help`` lists the benchmarks by name, now that
each benchmark module declares its own subcommand (the entries are the same)."""

from __future__ import annotations

import difflib
from pathlib import Path

from tests.cli_help import file_name, help_texts

SAVED = Path(__file__).resolve().parent / "data" / "cli_help"


def test_every_help_text_is_the_saved_one() -> None:
    texts = help_texts()
    saved = {p.name for p in SAVED.glob("*.txt")}
    missing = sorted(saved - {file_name(prog) for prog in texts})
    assert not missing, f"commands gone from the command line: {missing}"
    for prog, text in texts.items():
        path = SAVED / file_name(prog)
        assert path.exists(), f"{prog} is new: save its help text in {SAVED}"
        before = path.read_text(encoding="utf-8")
        assert text == before, f"{prog} --help changed:\n" + "".join(difflib.unified_diff(
            before.splitlines(True), text.splitlines(True), "saved", "now"))
