"""The RL baselines in the experiments: one job per (domain, family, task, method, seed).

A job trains the method on one training task, evaluating its greedy policy (exploration
off, fresh episodes from the starts every method is evaluated from) at every checkpoint,
with each episode's outcome and the skill failures the training has met so far,
then measures generalisation on the unseen task of the same index: Q-learning carries on
from the tables it has (warm start; the paper's re-training) with an empty replay buffer,
since the old experiences hold the old automaton's states, rewards and terminal flags;
QRM starts from scratch, as the paper shows it, since its tables are indexed by the
automaton's states and a new instruction brings a new automaton. The x-axis is training
operators, the cost a user pays; evaluation operators are recorded beside, not counted.

Checkpoints lie on a log-spaced grid (``checkpoint_grid``): 25, 50, 100, 200, 300, 500,
750 and 1,000 operators, then every 500 up to 5,000 and every 1,000 after, so that a
baseline that learns in a few hundred operators is not rounded up to the first 500.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ltl2pddl.app.experiments.tasks import Split
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.ltl.samplers import Family

METHODS = ("q-learning", "qrm")
SETTINGS = ("tuned", "reference")
"""``tuned``: ours (``TabularConfig``'s defaults: α 0.5, ε from 1 to 0.1 over 10,000
operators, Q₀ 1, 32 replayed experiences per operator). ``reference``: those of the
reference QRM implementation (Icarte et al.'s ``reward_machines``: α 0.1, constant ε 0.1,
Q₀ 2, one online update per operator), for the sensitivity row."""

LOG_GRID = (25, 50, 100, 200, 300, 500, 750, 1000)
"""The first checkpoints (then every 500 up to 5,000, then every 1,000)."""


def checkpoint_grid(steps: int, every: int | None = None) -> tuple[int, ...]:
    """The operator counts of a phase of ``steps`` at which the policy is evaluated, after
    the one at 0: ``every`` apart, or ``LOG_GRID`` and beyond it every 500 up to 5,000 and
    every 1,000 after. The phase's last operator is always a checkpoint."""
    if every is not None:
        grid = list(range(every, steps + 1, every))
    else:
        grid = [c for c in LOG_GRID if c <= steps]
        count = LOG_GRID[-1]
        while True:
            count += 500 if count < 5000 else 1000
            if count > steps:
                break
            grid.append(count)
    if steps and (not grid or grid[-1] != steps):
        grid.append(steps)
    return tuple(grid)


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
    every: int | None
    """Training operators between two evaluations (None: the log-spaced
    ``checkpoint_grid``)."""
    episodes: int
    """Evaluation episodes per checkpoint."""
    max_steps: int = 100
    actions: str = "all"
    """The operators the agent chooses among: every grounding (``all``, the default, as
    the paper's baselines; most fail where the agent is, which our data collection pays
    for too), or those its skills offer where it stands (``local``: options with
    initiation sets, which hand the agent the preconditions)."""
    settings: str = "tuned"
    """The learner's hyper-parameters (``SETTINGS``)."""
    physics: bool = False
    """Train and evaluate in the domain's PyBullet world (``physical_world``), not its twin."""

    @property
    def key(self) -> str:
        settings = "" if self.settings == "tuned" else f"-{self.settings}"
        return (f"{'physical_' if self.physics else ''}{self.method}{settings}-{self.actions}_"
                f"{self.domain}_{self.family}_task={self.task}_seed={self.seed}")

    @property
    def label(self) -> str:
        """The method's name in the rows: ``qrm``, or ``qrm-reference`` at the reference
        settings (another curve)."""
        return self.method if self.settings == "tuned" else f"{self.method}-{self.settings}"


def make_learner(method: str, seed: int, settings: str = "tuned") -> Any:
    from learners.baselines import QRM, DoubleQLearning, TabularConfig
    from ltl2pddl.errors import UnknownName

    if settings == "tuned":
        config = TabularConfig(seed=seed)
    elif settings == "reference":
        config = TabularConfig(learning_rate=0.1, epsilon_start=0.1, epsilon_end=0.1,
                               epsilon_decay_steps=0, initial_q=2.0, buffer_size=1,
                               batch_size=1, updates_per_step=1, seed=seed)
    else:
        raise UnknownName(f"unknown baseline settings {settings!r}; use one of: "
                          f"{', '.join(SETTINGS)}")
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
        learner = make_learner(job.method, job.seed, job.settings)
        rows += _phase(job, learner, world, judge, "train", job.train_steps)
        if job.method == "qrm":  # its tables are the old automaton's states
            learner = make_learner(job.method, job.seed, job.settings)
        else:  # the warm start keeps the tables, not the old task's experiences
            learner.forget_experiences()
        rows += _phase(job, learner, world, judge, "new", job.new_steps)
    return rows


def _phase(job: BaselineJob, learner: Any, world: SymbolicWorld, judge: SymbolicWorld,
           split: Split, steps: int) -> list[dict[str, Any]]:
    """``steps`` training operators on the task of ``split``, evaluated in ``judge`` (a
    world of its own, so evaluating does not end the training episode) at the start and
    at every count of ``checkpoint_grid``. Training in pieces between checkpoints is
    training in one go (``TabularLearner.train`` continues the episode)."""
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
    failures_before = skill_failures(world)
    start = evaluation_seed(job.seed, job.family, split, job.task)
    rows: list[dict[str, Any]] = []

    def checkpoint() -> None:
        result = learner.evaluate(evaluation, job.episodes, seed=start)
        rows.append({
            "domain": job.domain, "method": job.label, "actions": job.actions,
            "seed": job.seed,
            "family": job.family, "split": split, "task": job.task, "formula": task.text,
            "steps": learner.training_steps - first, "episodes": result.episodes,
            "successes": result.successes, "success_rate": result.success_rate,
            "outcomes": "".join("s" if ok else "f" for ok in result.outcomes),
            "evaluation_operators": result.steps,
            "skill_failures": ("" if failures_before is None
                               else (skill_failures(world) or 0) - failures_before),
        })

    checkpoint()
    done = 0
    for count in checkpoint_grid(steps, job.every):
        learner.train(env, count - done)
        done = count
        checkpoint()
    return rows


def skill_failures(world: SymbolicWorld) -> int | None:
    """How many operators the world's skills have failed so far although their
    precondition held: PyBullet's ``stats["effect_failed"]``, the twin's injected
    failures; None where the world does not count them (Room)."""
    stats = getattr(world, "stats", None)
    if isinstance(stats, dict) and isinstance(stats.get("effect_failed"), int):
        return int(stats["effect_failed"])
    injected = getattr(world, "injected", None)
    return injected if isinstance(injected, int) else None
