"""What makes the paper's comparison fair: the baselines re-train on the new task's
experiences only, are evaluated on a grid fine enough not to round them up, choose among
every grounding by default, and can run at the reference implementation's settings."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from learners.baselines import TabularConfig
from ltl2pddl.app.cli import main
from ltl2pddl.app.experiments import baselines
from ltl2pddl.app.experiments.baselines import BaselineJob, checkpoint_grid, make_learner
from ltl2pddl.app.experiments.sweep import SweepOptions, baseline_jobs, counterexample_jobs


def test_q_learning_re_trains_with_its_tables_and_an_empty_buffer(
        monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[dict[str, Any]] = []
    phase = baselines._phase

    def spy(job: BaselineJob, learner: Any, world: Any, judge: Any, split: str,
            steps: int) -> list[dict[str, Any]]:
        seen.append({"split": split, "buffer": len(learner.buffer),
                     "entries": sum(len(t.entries()) for t in learner.tables.values()),
                     "learner": id(learner)})
        return phase(job, learner, world, judge, split, steps)  # type: ignore[arg-type]

    monkeypatch.setattr(baselines, "_phase", spy)
    for method in ("q-learning", "qrm"):
        baselines.run_baseline(BaselineJob("reacher", "sequential", 0, method, 0, 2, 300, 50,
                                           None, 1))
    (q_train, q_new), (r_train, r_new) = seen[:2], seen[2:]
    assert q_train["buffer"] == q_train["entries"] == 0
    # warm start: the same tables, learned on the old task, without its experiences
    assert q_new["learner"] == q_train["learner"] and q_new["entries"] > 0
    assert q_new["buffer"] == 0
    # QRM's tables are indexed by the old automaton's states: a fresh learner
    assert r_new["learner"] != r_train["learner"] and r_new["entries"] == r_new["buffer"] == 0


def test_checkpoints_are_log_spaced_and_end_at_the_budget() -> None:
    assert checkpoint_grid(1000) == (25, 50, 100, 200, 300, 500, 750, 1000)
    grid = checkpoint_grid(20_000)
    assert grid[:10] == (25, 50, 100, 200, 300, 500, 750, 1000, 1500, 2000)
    assert grid[-3:] == (18_000, 19_000, 20_000) and 5000 in grid and 5500 not in grid
    assert checkpoint_grid(120) == (25, 50, 100, 120)
    assert checkpoint_grid(150, every=50) == (50, 100, 150)
    rows = baselines.run_baseline(BaselineJob("reacher", "sequential", 0, "qrm", 0, 2, 120,
                                              30, None, 1))
    assert [(r["split"], r["steps"]) for r in rows] == [
        ("train", s) for s in (0, 25, 50, 100, 120)] + [("new", s) for s in (0, 25, 30)]


def test_the_sweep_offers_every_grounding_by_default_and_local_ones_on_request() -> None:
    options = SweepOptions(domains=("blocks",), tasks=1, seeds=1)
    assert {job.actions for job in baseline_jobs(options)} == {"all"}
    assert all(job.every is None for job in baseline_jobs(options))
    local = SweepOptions(domains=("blocks",), tasks=1, seeds=1, actions="local")
    assert {job.actions for job in baseline_jobs(local)} == {"local"}
    full = SweepOptions()
    seeds = {job.domain: set() for job in baseline_jobs(full)}  # type: dict[str, set[int]]
    for job in baseline_jobs(full):
        seeds[job.domain].add(job.seed)
    assert {d: len(s) for d, s in seeds.items()} == {"room": 3, "reacher": 5, "blocks": 5}
    budgets = sorted({(j.method, j.train_steps) for j in counterexample_jobs(full)})
    assert budgets == [("ours-ltl2pddl-vi", 0)] + [
        (m, s) for m in ("q-learning", "qrm") for s in (1000, 2000, 5000, 10_000, 20_000)]


def test_the_reference_settings_are_those_of_the_reference_implementation() -> None:
    learner = make_learner("qrm", 3, "reference")
    assert learner.config == TabularConfig(
        learning_rate=0.1, epsilon_start=0.1, epsilon_end=0.1, epsilon_decay_steps=0,
        initial_q=2.0, buffer_size=1, batch_size=1, updates_per_step=1, seed=3)
    assert make_learner("qrm", 3).config == TabularConfig(seed=3)
    job = BaselineJob("reacher", "sequential", 0, "qrm", 0, 2, 50, 25, None, 1,
                      settings="reference")
    assert job.label == "qrm-reference" and "qrm-reference-all_" in job.key
    rows = baselines.run_baseline(job)
    assert {r["method"] for r in rows} == {"qrm-reference"}


def test_a_one_online_update_learner_replays_exactly_its_last_step() -> None:
    """Buffer and batch of one: the replayed experience is the one just taken."""
    from learners.baselines import TaskEnv
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula
    from skills.reacher.twin import ReacherTwin

    learner = make_learner("q-learning", 0, "reference")
    world = ReacherTwin()
    env = TaskEnv(world, ltl_to_automaton(parse_formula("F AtRed()", world.universe)))
    taken: list[Any] = []
    replayed: list[Any] = []
    remember, learn = learner.remember, learner.learn
    learner.remember = lambda t: taken.append(remember(t)) or taken[-1]  # type: ignore
    learner.learn = lambda e, env: (replayed.append(e), learn(e, env))  # type: ignore
    learner.train(env, 40)
    assert replayed == taken and len(taken) == 40


def test_the_counterexample_runs_at_the_training_budget_given(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiments", "--parts", "counterexample", "--train-steps", "200",
                 "--seeds", "1", "--out", str(tmp_path), "--quiet", "--workers", "1"]) == 0
    rows = (tmp_path / "counterexample.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("method,actions,seed,training_operators")
    assert {r.split(",")[3] for r in rows[2:]} == {"200"}
    assert "| q-learning | 200 |" in (tmp_path / "summary.md").read_text()
    capsys.readouterr()
