"""Our method in the experiments: random data → learned rules → plan → execute, replan.

A job per (domain, seed, data budget): a sweep is then many short jobs, which resume and
spread over workers well. Its x-axis is the operators the random policy executed to
collect the data (the cost a user pays); nothing is trained per task. For each data
budget (the first N operators of one seeded collection of trajectories of at most 100,
so a larger budget extends a smaller one) the rules are learned once and every task, the
training ones and the unseen ones alike, is followed from fresh starts with
``ltl2pddl.execution.follow``: plan on the learned model (value iteration by default, or
any engine, e.g. Fast Downward on the exported product), execute with the skills, replan
on surprises. The model is reused across tasks, which is the method's answer to
generalisation: 0 new steps.

Evaluation starts are those the baselines are evaluated from (``evaluation_seed``), so
every method meets the same start states.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

from ltl2pddl.ltl.samplers import FAMILIES

EVALUATION_SEED_BASE = 7_000_000
"""Far from the seeds data collection and training draw their starts from."""


def evaluation_seed(seed: int, family: str, split: str, task: int) -> int:
    """Evaluation episode ``i`` of a task starts from this ``+ i`` (redrawn where the start
    already decides the task, ``reset_undecided``), for every method: the baselines'
    ``evaluate(env, episodes, seed)`` draws its starts so."""
    return EVALUATION_SEED_BASE + 1000 * (zlib.crc32(
        f"{seed}:{family}:{split}:{task}".encode()) % 1_000_000)


def first_operators(trajectories: tuple[tuple[Any, ...], ...], n: int
                    ) -> tuple[tuple[Any, ...], ...]:
    """The first ``n`` transitions, in trajectories (the last one cut short)."""
    kept: list[tuple[Any, ...]] = []
    left = n
    for trajectory in trajectories:
        if left <= 0:
            break
        kept.append(trajectory[:left])
        left -= len(kept[-1])
    return tuple(kept)


@dataclass(frozen=True)
class OursJob:
    domain: str
    seed: int
    budgets: tuple[int, ...]
    """Operators of random data the model is learned from, one curve point each."""
    tasks: int
    """Training tasks per family, and as many unseen ones."""
    episodes: int
    """Evaluation episodes per task and budget."""
    planner: str = "ltl2pddl-vi"
    max_steps: int = 100
    physics: bool = False
    """Collect, and follow the tasks, in the domain's PyBullet world, not its twin."""
    evaluated: int | None = None
    """Follow only the first this many tasks of each list (None: all ``tasks``)."""

    @property
    def key(self) -> str:
        return (f"{'physical_' if self.physics else ''}ours_{self.planner}_{self.domain}_"
                f"seed={self.seed}_budgets={'+'.join(map(str, self.budgets))}")


def run_ours(job: OursJob) -> list[dict[str, Any]]:
    """Collect once, then per budget learn and follow every task; a row per (budget,
    task)."""
    from learners import learn_model
    from learners.baselines import TaskEnv, reset_undecided
    from ltl2pddl.app.experiments.domains import subgoals, world_of
    from ltl2pddl.app.experiments.tasks import task_list
    from ltl2pddl.data.collect import collect_dataset
    from ltl2pddl.data.dataset import Dataset
    from ltl2pddl.engines.status import PlanStatus
    from ltl2pddl.execution.follow import follow
    from ltl2pddl.ltl import ltl_to_automaton

    rows: list[dict[str, Any]] = []
    with world_of(job.domain, job.physics) as world:
        atoms = subgoals(job.domain, world)
        most = max(job.budgets)
        data = collect_dataset(world, -(-most // job.max_steps), job.max_steps, seed=job.seed)
        tasks = [(family, split, i, task) for family in FAMILIES for split in ("train", "new")
                 for i, task in enumerate(task_list(job.domain, family, split, job.tasks,
                                                    atoms)[:job.evaluated])]
        automata = [ltl_to_automaton(task.formula) for *_, task in tasks]
        for budget in sorted(job.budgets):
            part = Dataset(data.universe, first_operators(data.trajectories, budget))
            model = learn_model(part, seed=job.seed, progress=False)
            for (family, split, i, task), automaton in zip(tasks, automata, strict=True):
                env = TaskEnv(world, automaton)
                successes = operators = timeouts = 0
                for episode in range(job.episodes):
                    *_, start = reset_undecided(
                        env, evaluation_seed(job.seed, family, split, i) + episode)
                    result = follow(world, model, automaton, job.planner, seed=start,
                                    max_replans=3, timeout=30.0)
                    successes += result.accepted
                    operators += result.operators
                    timeouts += result.planner_status is PlanStatus.TIMEOUT
                rows.append({
                    "domain": job.domain, "method": f"ours-{job.planner}", "seed": job.seed,
                    "family": family, "split": split, "task": i, "formula": task.text,
                    "steps": len(part), "trajectories": len(part.trajectories),
                    "episodes": job.episodes,
                    "successes": successes, "success_rate": successes / job.episodes,
                    "evaluation_operators": operators, "rules": len(model.rules),
                    "planner_timeouts": timeouts,
                })
    return rows
