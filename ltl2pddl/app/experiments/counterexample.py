"""The paper's counter-example: plan lengths of each method's greedy behaviour against the
optimum.

Room's counter-example layout joins r1 and r4 only through a red lock whose key lies in
r8; the instruction visits r3, r2, r1 and then r4 (over ``At``, so the order is forced)
and never mentions the key. The paper claims QRM's greedy policy is sub-optimal there:
it fetches the key within the 1→4 subtask instead of on the way from 2 to 1. Each job
measures one method on one seed from the layout's fixed start (r6): the operators its
greedy behaviour takes to satisfy the instruction, against BFS over the explicit product
of the learned model (exact, the optimum for unit costs). Each baseline runs at several
training budgets, since a sub-optimality that a short training shows may be gone after a
long one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

FORMULA = "F(At(r3) & F(At(r2) & F(At(r1) & F At(r4))))"
LAYOUT = "counterexample"
OURS = "ours-ltl2pddl-vi"
METHODS = (OURS, "q-learning", "qrm")


@dataclass(frozen=True)
class CounterexampleJob:
    method: str
    seed: int
    train_steps: int
    """Training operators of a baseline (ours: 0, it learns from the K = 50 trajectories
    of the paper)."""
    actions: str = "all"
    """The baseline's operators (``BaselineJob.actions``)."""

    @property
    def key(self) -> str:
        if self.method == OURS:
            return f"counterexample_{self.method}_seed={self.seed}"
        return (f"counterexample_{self.method}-{self.actions}_steps={self.train_steps}_"
                f"seed={self.seed}")


def run_counterexample(job: CounterexampleJob) -> list[dict[str, Any]]:
    from learners import learn_model
    from learners.baselines import TaskEnv
    from learners.baselines.task_env import ActionSet
    from ltl2pddl.app.domains import room_dataset
    from ltl2pddl.app.experiments.baselines import make_learner
    from ltl2pddl.engines.bfs import shortest_plan
    from ltl2pddl.execution.follow import follow
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula
    from skills.room import RoomLayout, RoomWorld

    with RoomWorld(RoomLayout.named(LAYOUT)) as world, \
            RoomWorld(RoomLayout.named(LAYOUT)) as judge:
        automaton = ltl_to_automaton(parse_formula(FORMULA, world.universe))
        data = room_dataset(seed=job.seed)  # the paper's K = 50 on the default layout
        model = learn_model(data, seed=job.seed, progress=False)
        start = world.reset(seed=0)
        optimum = shortest_plan(model, world.universe, start, automaton)
        optimal = len(optimum.plan) if optimum.plan is not None else None
        if job.method.startswith("ours"):
            steps = len(data)
            result = follow(world, model, automaton, job.method.removeprefix("ours-"), seed=0)
            accepted, length, route = result.accepted, result.operators, [
                str(s.action) for s in result.steps]
        else:
            learner = make_learner(job.method, job.seed)
            actions: ActionSet = job.actions  # type: ignore[assignment]  # TaskEnv checks it
            learner.train(TaskEnv(world, automaton, actions=actions), job.train_steps)
            steps = job.train_steps
            env = TaskEnv(judge, automaton, actions=actions)
            env.reset(0)
            route, accepted = [], False
            while not env.over:
                t = env.step(learner.greedy_action(env.z, env.s, env.actions()))
                route.append(str(t.a))
                accepted = t.accepted
            length = len(route)
    return [{"method": job.method, "actions": "" if job.method == OURS else job.actions,
             "seed": job.seed, "training_operators": steps,
             "satisfied": accepted, "operators": length, "optimal": optimal,
             "route": " ".join(route)}]
