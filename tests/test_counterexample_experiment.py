"""The counter-example measured per method: operators of the greedy behaviour against BFS."""

from __future__ import annotations

from ltl2pddl.app.experiments.counterexample import CounterexampleJob, run_counterexample
from ltl2pddl.app.experiments.report import counterexample_table


def test_ours_is_optimal_and_a_short_trained_baseline_is_reported_as_it_is() -> None:
    (ours,) = run_counterexample(CounterexampleJob("ours-ltl2pddl-vi", 0, 0))
    assert ours["satisfied"] and ours["operators"] == ours["optimal"] == 8
    assert ours["route"].split()[-1] == "FromTo(r1,r4)" and "FromTo(r5,r8)" in ours["route"]
    assert 4000 < ours["training_operators"] <= 5000  # K = 50 trajectories of at most 100
    (q,) = run_counterexample(CounterexampleJob("qrm", 0, 300))
    assert q["training_operators"] == 300 and q["optimal"] == 8
    assert q["satisfied"] == (q["route"].split()[-1:] == ["FromTo(r1,r4)"])
    table = counterexample_table([{k: str(v) for k, v in r.items()} for r in (ours, q)])
    assert "| ours-ltl2pddl-vi | " in table and "| 1/1 | 8.0 (8) | 8 |" in table
