"""Every engine on sampled LTL tasks over one model, checked against BFS on the explicit product.

``examples/check_engines.py`` runs it at the paper's scale (100 tasks per family);
the tests run a few tasks per family. Each engine's answer is one of: a plan that
UP's PlanValidator accepts on the product and that replays through the model and
automaton, or a proof of unsolvability that BFS confirms. Optimal engines (those whose
UP class guarantees optimal plans, see ``ltl2pddl.engines.registry``) must match BFS's
plan length.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ltl2pddl.backends import Backend
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import State, Universe
from ltl2pddl.engines import registry
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.ltl import ltl_to_automaton
from ltl2pddl.ltl.samplers import Task

if TYPE_CHECKING:  # unified-planning is imported when a product is compiled, not before
    from ltl2pddl.compile.product import ProductProblem
    from ltl2pddl.execution.plan import PlannedTask

ALL_ENGINES = registry.names()
"""Every engine of the registry, in its order."""


@dataclass(frozen=True)
class EngineOutcome:
    task: str
    family: str
    engine: str
    status: PlanStatus
    length: int | None
    bfs_length: int | None
    seconds: float
    problem: str = ""

    @property
    def ok(self) -> bool:
        """A valid plan or a correct proof of unsolvability; optimal engines as short as BFS."""
        if self.problem:
            return False
        if self.status is PlanStatus.UNSOLVABLE:
            return self.bfs_length is None
        if self.status is not PlanStatus.SOLVED or self.length is None \
                or self.bfs_length is None:
            return False
        if registry.optimal(self.engine):
            return self.length == self.bfs_length
        return self.length >= self.bfs_length


def solve_and_check(
    product: ProductProblem,
    model: LearnedModel,
    engine: str,
    timeout: float,
    memory_mb: int | None = None,
) -> PlannedTask:
    """Solve a compiled product and validate the plan twice (UP, then replay)."""
    from ltl2pddl.execution.plan import plan_task

    return plan_task(model, product, engine, timeout=timeout, memory_mb=memory_mb)


def check_tasks(
    model: LearnedModel,
    universe: Universe,
    init: State,
    tasks: Iterable[Task],
    engines: Sequence[str] = ALL_ENGINES,
    timeout: float = 60.0,
    encoding: str = "single",
    backend: Backend | None = None,
    progress: bool = False,
    description: str = "tasks",
) -> list[EngineOutcome]:
    """Every engine on every task, against BFS over the explicit product of the model and
    the task's single minimal automaton. ``encoding`` is how the product the engines read
    is compiled (``conjunction.ENCODINGS``), so that both encodings face the same
    reference; a plan is also replayed through the automaton it was compiled with.

    One job per task on ``backend`` (default: in this process, one at a time), the
    outcomes in the tasks' order. A task whose job failed for good fails the check
    (``JobsFailed``, naming it): a missing answer is not a correct one."""
    from tqdm.auto import tqdm

    from ltl2pddl.backends import JobsFailed
    from ltl2pddl.backends.local import LocalBackend

    chosen = backend if backend is not None else LocalBackend(1)
    jobs = [(model, universe, init, task, tuple(engines), timeout, encoding) for task in tasks]
    answers: dict[int, list[EngineOutcome]] = {}
    failed = []
    with tqdm(total=len(jobs), desc=description, unit="task", disable=not progress) as bar:
        for outcome in chosen.run(_check_task, jobs):
            if outcome.value is None:
                failed.append((jobs[outcome.index][3].text, outcome))
            else:
                answers[outcome.index] = outcome.value
            bar.update()
    if failed:
        raise JobsFailed(failed, len(jobs))
    return [o for i in range(len(jobs)) for o in answers[i]]


def _check_task(state: object, job: tuple[LearnedModel, Universe, State, Task,
                                          tuple[str, ...], float, str]
                ) -> list[EngineOutcome]:
    """Every engine on one task: a backend's job."""
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.ltl.conjunction import instruction_automaton

    model, universe, init, task, engines, timeout, encoding = job
    automaton = ltl_to_automaton(task.formula, semantics=task.semantics)
    bfs = shortest_plan(model, universe, init, automaton)
    bfs_length = len(bfs.plan) if bfs.plan is not None else None
    compiled = instruction_automaton(task.formula, task.semantics, encoding)
    product = compile_product(model, universe, init, compiled)
    outcomes = []
    for engine in engines:
        answer = solve_and_check(product, model, engine, timeout)
        problem = "" if answer.status.decided else answer.message
        length = len(answer.plan) if answer.plan is not None else None
        outcomes.append(EngineOutcome(task.text, task.family, engine, answer.status,
                                      length, bfs_length, answer.seconds, problem))
    return outcomes


def summary_table(outcomes: Sequence[EngineOutcome]) -> str:
    """Markdown: per family and engine, how many tasks were answered correctly."""
    families = sorted({o.family for o in outcomes})
    engines = list(dict.fromkeys(o.engine for o in outcomes))
    lines = ["| family | engine | tasks | valid plan | proved unsolvable | wrong or missing "
             "| mean s |", "|---|---|---|---|---|---|---|"]
    for family in families:
        for engine in engines:
            rows = [o for o in outcomes if o.family == family and o.engine == engine]
            if not rows:
                continue
            solved = sum(o.ok and o.status is PlanStatus.SOLVED for o in rows)
            unsolvable = sum(o.ok and o.status is PlanStatus.UNSOLVABLE for o in rows)
            wrong = sum(not o.ok for o in rows)
            mean = sum(o.seconds for o in rows) / len(rows)
            lines.append(f"| {family} | {engine} | {len(rows)} | {solved} | {unsolvable} | "
                         f"{wrong} | {mean:.2f} |")
    return "\n".join(lines)
