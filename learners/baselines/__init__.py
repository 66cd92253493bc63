"""The paper's RL baselines: agents that satisfy an LTL task with the domain's skills
without learning the world's rules (Xu & Fekri, IJCNN 2022).

* :class:`TaskEnv`: a task in a world as episodes of operator executions;
* :class:`DoubleQLearning`: Baseline 1, tabular double Q-learning over ``(z, s, op)``;
* :class:`QRM`: Baseline 2, Q-learning for reward machines (one table per automaton state,
  counterfactual updates);
* :class:`Method`: the protocol both satisfy, :class:`TabularConfig` their settings.

Pure Python (no torch); ``import ltl2pddl`` does not import this package.
"""

from learners.baselines.common import (
    Callback,
    EvaluationResult,
    Method,
    Progress,
    TabularConfig,
    TabularLearner,
    TrainingReport,
)
from learners.baselines.qlearning import DoubleQLearning
from learners.baselines.qrm import QRM
from learners.baselines.task_env import TaskEnv, Transition, reset_undecided, task_reward

__all__ = [
    "QRM",
    "Callback",
    "DoubleQLearning",
    "EvaluationResult",
    "Method",
    "Progress",
    "TabularConfig",
    "TabularLearner",
    "TaskEnv",
    "TrainingReport",
    "Transition",
    "reset_undecided",
    "task_reward",
]
