"""``ltl2pddl bench adapt``: the thin-data model fails without adaptation and stops failing
with it, and the reading counts what the target is about; ``bench startup`` times what it
names."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import pytest

from ltl2pddl.app.bench.adapt import (
    AdaptOptions,
    TaskRow,
    after_relearning,
    last_refused,
    run,
    target_missed,
)


@pytest.mark.engines
def test_the_bench_shows_what_adaptation_changes(tmp_path: Path) -> None:
    options = AdaptOptions(domains=("doors",), walks=(2,), learners=("lnn-unsafe",), tasks=3,
                           max_replans=2, timing=False, out=tmp_path)
    assert run(options) == 0
    with (tmp_path / "adapt.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    fixed = [r for r in rows if r["adapt"] == "False"]
    adapting = [r for r in rows if r["adapt"] == "True"]
    assert len(fixed) == len(adapting) == 3
    assert [r["formula"] for r in fixed] == [r["formula"] for r in adapting]  # same tasks
    # the model misses ¬locked(k): every task walks into a locked door, again and again
    assert all(r["accepted"] == "False" and r["events"].startswith("refused:pass")
               for r in fixed)
    # adapting, the first refusal is learned from and no later plan is refused
    assert all(r["accepted"] == "True" for r in adapting)
    assert adapting[0]["events"] == "refused:pass;relearned:pass"
    assert all(r["refused"] == "0" for r in adapting[1:])
    table = (tmp_path / "adapt.md").read_text(encoding="utf-8")
    assert "| doors | lnn-unsafe | 2 | no | 0/3 (0%) |" in table
    assert "| doors | lnn-unsafe | 2 | yes | 3/3 (100%) |" in table


def test_a_second_run_refuses_to_replace_the_tables(tmp_path: Path) -> None:
    from ltl2pddl.io.files import RefusingToOverwrite

    (tmp_path / "adapt.md").write_text("mine\n", encoding="utf-8")
    with pytest.raises(RefusingToOverwrite, match="adapt.md"):
        run(AdaptOptions(domains=("doors",), tasks=1, timing=False, out=tmp_path))
    assert (tmp_path / "adapt.md").read_text(encoding="utf-8") == "mine\n"


def _row(task: int, events: str, accepted: bool = True, seed: int = 0) -> TaskRow:
    refused = sum(e.startswith("refused") for e in events.split(";") if e)
    return TaskRow("doors", "lnn-unsafe", 2, seed, True, task, "F at(cell1)", accepted, 3,
                   refused, refused, events.count("relearned"), 0.0, 0.0, 0.0, events, "")


def test_refusals_after_relearning_are_counted_per_operator_and_seed() -> None:
    rows = [_row(0, "refused:pass;relearned:pass"), _row(1, ""),
            _row(2, "refused:take;relearned:take"), _row(3, "refused:pass"),
            _row(0, "refused:pass", seed=1)]  # another seed's run starts afresh
    assert after_relearning(rows) == 1
    assert last_refused(rows) == 4
    assert target_missed(rows) == ["doors: 1 refusals after relearning their operator"]
    failing = [replace(r, accepted=False) for r in rows[:3]] + rows[3:]
    assert target_missed(failing)[0] == "doors: 40% of the tasks satisfied, not 95%"


def test_bench_startup_times_the_mistakes_it_names(tmp_path: Path) -> None:
    """Each case exits as a user would see it (0 for --help, 2 for the typo and the unknown
    planner; a wrong code stops the bench); the figures themselves are not asserted."""
    from ltl2pddl.app.bench import startup

    startup.run(tmp_path, repeats=1)
    table = (tmp_path / "startup.md").read_text(encoding="utf-8")
    for case in ("ltl2pddl --help", "a typo in --formula (Visted)", "an unknown planner"):
        assert f"| {case} | " in table
    assert "a typo answered in" in table
