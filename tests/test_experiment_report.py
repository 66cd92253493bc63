"""The experiments' summary: operators to 90% success, censored where never reached."""

from __future__ import annotations

from ltl2pddl.app.experiments.report import (
    curves,
    steps_to,
    summary_table,
    timeouts_line,
    twin_agreement,
)


def _rows(method: str, split: str, rates: dict[int, list[float]]) -> list[dict[str, str]]:
    return [{"domain": "room", "family": "sequential", "split": split, "method": method,
             "steps": str(steps), "success_rate": str(rate)}
            for steps, values in rates.items() for rate in values]


OURS = (_rows("ours-ltl2pddl-vi", "train", {10: [0.0, 0.5], 100: [1.0, 0.8], 200: [1.0, 1.0]})
        + _rows("ours-ltl2pddl-vi", "new", {10: [0.0, 0.0], 200: [1.0, 0.9]}))
BASELINES = (_rows("q-learning", "train", {0: [0.0, 0.0], 500: [0.8, 1.0], 1000: [1.0, 1.0]})
             + _rows("q-learning", "new", {0: [0.0, 0.0], 500: [0.2, 0.4]}))


def test_the_first_count_whose_mean_reaches_90_percent() -> None:
    points = curves(OURS)[("room", "sequential", "train", "ours-ltl2pddl-vi")]
    assert [(p.steps, p.mean) for p in points] == [(10, 0.25), (100, 0.9), (200, 1.0)]
    assert steps_to(points) == 100
    assert points[0].low == 0.0 and points[-1].low == points[-1].high == 1.0


def test_the_table_gives_each_baselines_ratio_and_a_lower_bound_where_censored() -> None:
    lines = summary_table(OURS, BASELINES).splitlines()
    assert lines[0] == ("| domain | family | ours-ltl2pddl-vi: data to 90% | "
                        "ours-ltl2pddl-vi: unseen, final success | q-learning: training to 90% "
                        "| q-learning: unseen, re-training to 90% | q-learning / ours (training) |")
    # ours: 100 operators, 95% on unseen tasks; Q-learning: 500 (5.0x), never on unseen
    assert lines[2] == "| room | sequential | 100 | 95% | 500 | > 500 (30% there) | 5.0x |"


def test_the_summary_counts_the_episodes_the_planner_ran_out_of_time_in() -> None:
    """A planner timeout is the one outcome that depends on the machine's load, so the
    summary says how many episodes it decided; rows from before the column count none."""
    rows = [{"episodes": "2", "planner_timeouts": "1"}, {"episodes": "2", "planner_timeouts": "0"},
            {"episodes": "4"}]
    assert timeouts_line(rows) == "Planner timeouts in our method's episodes: 1 of 8 (12%)."


def test_pybullet_rows_are_compared_with_the_twins_where_both_ran_the_same() -> None:
    """The twin stands for PyBullet only if their checkpoints agree; a disagreement is
    named. Q-learning's re-training starts from a different training length in the two,
    so it is not compared, whatever it says."""
    def row(method: str, split: str, steps: int, successes: int, episodes: int
            ) -> dict[str, str]:
        return {"domain": "blocks", "family": "sequential", "task": "2", "method": method,
                "seed": "0", "split": split, "steps": str(steps),
                "successes": str(successes), "episodes": str(episodes),
                "success_rate": str(successes / episodes)}

    physical = [row("qrm", "train", 500, 3, 3), row("qrm", "train", 2000, 0, 3),
                row("qrm", "new", 500, 3, 3), row("q-learning", "new", 500, 0, 3)]
    twin = [row("qrm", "train", 500, 5, 5), row("qrm", "train", 2000, 1, 5),
            row("qrm", "new", 500, 5, 5), row("q-learning", "new", 500, 5, 5)]
    assert twin_agreement(physical, twin).splitlines()[1:] == [
        "- blocks: 2 of 3 comparable checkpoints with the twin's outcomes (not: qrm "
        "sequential task 2 train at 2000: 0/3 in PyBullet, 1/5 on the twin)"]
    # episode by episode where the rows say: the twin's first three are PyBullet's three
    physical[0]["outcomes"], twin[0]["outcomes"] = "sfs", "sfsff"  # 2/3 and 2/5: the same
    physical[1]["outcomes"], twin[1]["outcomes"] = "ssf", "sfsss"  # differ in episode 2
    physical[2]["outcomes"], twin[2]["outcomes"] = "sss", "sssss"
    assert twin_agreement(physical, twin).splitlines()[1:] == [
        "- blocks: 2 of 3 comparable checkpoints with the twin's outcomes (not: qrm "
        "sequential task 2 train at 2000: ssf in PyBullet, sfs on the twin)"]


def test_skill_failures_are_counted_at_each_phases_last_checkpoint() -> None:
    from ltl2pddl.app.experiments.report import skill_failures_line

    def row(split: str, steps: int, failures: str, domain: str = "blocks") -> dict[str, str]:
        return {"domain": domain, "method": "qrm", "family": "sequential", "task": "0",
                "seed": "0", "split": split, "steps": str(steps), "skill_failures": failures}

    rows = [row("train", 0, "0"), row("train", 2000, "3"), row("train", 500, "1"),
            row("new", 1000, "1"), row("new", 1000, "", domain="room")]
    assert skill_failures_line(rows, "in PyBullet") == (
        "Skill failures met by the baselines' training in PyBullet: blocks 4 of 3000 "
        "operators.")
    assert skill_failures_line([row("new", 10, "", domain="room")], "here") is None


def test_generalisation_charges_ours_its_data_once_and_a_baseline_every_task() -> None:
    """Two training and two unseen tasks. Ours solves all four from 100 operators of data;
    the baseline needs 200 + 300 on the training tasks and 50 on one unseen task, and
    never solves the other within its 1,000: a total of at least 1,550."""
    from ltl2pddl.app.experiments.report import generalisation, generalisation_table

    def row(method: str, split: str, task: int, steps: int, rate: float) -> dict[str, str]:
        return {"domain": "room", "family": "sequential", "method": method, "split": split,
                "task": str(task), "seed": "0", "steps": str(steps),
                "success_rate": str(rate), "episodes": "5", "successes": str(int(5 * rate))}

    ours = [row("ours-ltl2pddl-vi", split, task, budget, 1.0 if budget == 100 or task else 0.5)
            for split in ("train", "new") for task in (0, 1) for budget in (10, 100)]
    costs = {("train", 0): 200, ("train", 1): 300, ("new", 0): 50, ("new", 1): None}
    base = [row("qrm", split, task, steps, 1.0 if cost is not None and steps >= cost else 0.2)
            for (split, task), cost in costs.items() for steps in (0, 50, 200, 300, 1000)]
    spent = generalisation(ours, base)
    assert spent[("room", "sequential", "ours-ltl2pddl-vi")].curve == ((10, 2), (100, 4))
    qrm = spent[("room", "sequential", "qrm")]
    assert (qrm.solved, qrm.tasks, qrm.operators) == (3, 4, 1550) and not qrm.complete
    assert qrm.curve == ((0, 0), (50, 1), (250, 2), (550, 3))  # cheapest first
    assert generalisation_table(ours, base).splitlines()[2] == (
        "| room | sequential | 4 | 100 (4/4) | > 1550 (3/4) | > 15.5x |")
