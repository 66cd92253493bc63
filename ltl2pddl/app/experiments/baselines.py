"""The RL baselines in the experiments: one job per (domain, family, task, method, seed).

A job trains the method on one training task, evaluating its greedy policy (exploration
off, fresh episodes from the starts every method is evaluated from) at every checkpoint,
then measures generalisation on the unseen task of the same index: Q-learning carries on
from the tables it has (warm start; the paper's re-training), QRM starts from scratch, as
the paper shows it, since its tables are indexed by the automaton's states and a new
instruction brings a new automaton. The x-axis is training operators, the cost a user
pays; evaluation operators are recorded beside, not counted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ltl2pddl.app.experiments.tasks import Split
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.ltl.samplers import Family

METHODS = ("q-learning", "qrm")


@dataclass(frozen=True)
class BaselineJob:
    domain: str
    family: str
    task: int
    method: str
    seed: int
    tasks: int
    """Tasks per family of the sweep (which training and unseen lists the task is of)."""
    train_steps: int
    new_steps: int
    every: int
    """Training operators between two evaluations."""
    episodes: int
    """Evaluation episodes per checkpoint."""
    max_steps: int = 100
    actions: str = "local"
    """The operators the agent chooses among: those its skills offer where it stands
    (``local``, the default: options with initiation sets, the stronger baseline), or
    every grounding (``all``, what our random data collection also draws from, most of
    which fail where the agent is)."""
    physics: bool = False
    """Train and evaluate in the domain's PyBullet world (``physical_world``), not its twin."""

    @property
    def key(self) -> str:
        return (f"{'physical_' if self.physics else ''}{self.method}-{self.actions}_"
                f"{self.domain}_{self.family}_task={self.task}_seed={self.seed}")


def make_learner(method: str, seed: int) -> Any:
    from learners.baselines import QRM, DoubleQLearning, TabularConfig
    from ltl2pddl.errors import UnknownName

    config = TabularConfig(seed=seed)
    if method == "q-learning":
        return DoubleQLearning(config)
    if method == "qrm":
        return QRM(config)
    raise UnknownName(f"unknown baseline {method!r}; use one of: {', '.join(METHODS)}")


def run_baseline(job: BaselineJob) -> list[dict[str, Any]]:
    """Train on the task, then on the unseen one; a row per checkpoint."""
    from ltl2pddl.app.experiments.domains import world_of

    rows: list[dict[str, Any]] = []
    with world_of(job.domain, job.physics) as world, world_of(job.domain, job.physics) as judge:
        learner = make_learner(job.method, job.seed)
        rows += _phase(job, learner, world, judge, "train", job.train_steps)
        if job.method == "qrm":  # its tables are the old automaton's states
            learner = make_learner(job.method, job.seed)
        rows += _phase(job, learner, world, judge, "new", job.new_steps)
    return rows


def _phase(job: BaselineJob, learner: Any, world: SymbolicWorld, judge: SymbolicWorld,
           split: Split, steps: int) -> list[dict[str, Any]]:
    """``steps`` training operators on the task of ``split``, evaluated in ``judge`` (a
    world of its own, so evaluating does not end the training episode) at the start and
    every ``job.every`` operators."""
    from learners.baselines import TaskEnv
    from learners.baselines.task_env import ActionSet
    from ltl2pddl.app.experiments.domains import subgoals
    from ltl2pddl.app.experiments.ours import evaluation_seed
    from ltl2pddl.app.experiments.tasks import task_list
    from ltl2pddl.ltl import ltl_to_automaton

    family: Family = job.family  # type: ignore[assignment]
    task = task_list(job.domain, family, split, job.tasks, subgoals(job.domain, world))[job.task]
    automaton = ltl_to_automaton(task.formula)
    actions: ActionSet = job.actions  # type: ignore[assignment]  # TaskEnv checks it
    env = TaskEnv(world, automaton, max_steps=job.max_steps, actions=actions)
    evaluation = TaskEnv(judge, automaton, max_steps=job.max_steps, actions=actions)
    first = learner.training_steps
    start = evaluation_seed(job.seed, job.family, split, job.task)
    rows: list[dict[str, Any]] = []

    def checkpoint(_: object = None) -> None:
        result = learner.evaluate(evaluation, job.episodes, seed=start)
        rows.append({
            "domain": job.domain, "method": job.method, "actions": job.actions,
            "seed": job.seed,
            "family": job.family, "split": split, "task": job.task, "formula": task.text,
            "steps": learner.training_steps - first, "episodes": result.episodes,
            "successes": result.successes, "success_rate": result.success_rate,
            "evaluation_operators": result.steps,
        })

    checkpoint()
    learner.train(env, steps, callback=checkpoint, every=job.every)
    return rows
