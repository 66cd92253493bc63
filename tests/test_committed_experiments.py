"""The experiments page's numbers come from the CSVs committed beside it (issue 26):
``ltl2pddl experiments --report-only --out docs/experiments`` redraws the committed
``summary.md`` byte for byte, and the figures the page shows, running nothing."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.app.experiments.report import REPORTED, Reported, summary_text

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = {"all-groundings": ROOT / "docs" / "experiments",
          "blocks-local-actions": ROOT / "docs" / "experiments" / "blocks_local",
          "counterexample-local-actions": ROOT / "docs" / "experiments" / "counterexample_local"}
"""The full sweep, and blocks and the counter-example with ``--baseline-actions local``."""


@pytest.mark.parametrize("folder", SWEEPS.values(), ids=SWEEPS.keys())
def test_the_committed_summary_is_what_the_committed_csvs_give(folder: Path) -> None:
    assert any((folder / f"{name}.gz").exists() for name in REPORTED), \
        f"{folder}: its CSVs are not committed"
    committed = (folder / "summary.md").read_text(encoding="utf-8")
    assert summary_text(Reported.read(folder)) + "\n" == committed


def test_report_only_redraws_the_summary_and_a_domains_figures(tmp_path: Path) -> None:
    for path in SWEEPS["all-groundings"].glob("*.csv.gz"):
        shutil.copy(path, tmp_path / path.name)
    assert main(["experiments", "--report-only", "--out", str(tmp_path),
                 "--domains", "reacher"]) == 0
    committed = SWEEPS["all-groundings"] / "summary.md"
    assert (tmp_path / "summary.md").read_bytes() == committed.read_bytes()
    for figure in ("reacher.png", "reacher_generalisation.png"):
        assert (tmp_path / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", figure
        assert (SWEEPS["all-groundings"] / figure).exists(), f"the page's {figure}"
