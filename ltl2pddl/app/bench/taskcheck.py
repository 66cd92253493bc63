"""Every engine on sampled LTL tasks over one model, checked against BFS on the explicit product.

``examples/check_engines.py`` runs it at the paper's scale (100 tasks per family);
the tests run a few tasks per family. Each engine's answer is one of: a plan that
UP's PlanValidator accepts on the product and that replays through the model and
automaton, or a proof of unsolvability that BFS confirms. Optimal engines must
match BFS's plan length.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ltl2pddl.compile.product import ProductProblem, compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction, State, Universe
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import InvalidPlan, solve
from ltl2pddl.execution.replay import replay
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import ltl_to_automaton
from ltl2pddl.ltl.samplers import Task

OPTIMAL_ENGINES = frozenset({"fast-downward-opt", "symk-opt"})
ALL_ENGINES = ("fast-downward", "fast-downward-opt", "symk-opt", "enhsp", "pyperplan")


@dataclass(frozen=True)
class EngineOutcome:
    task: str
    family: str
    engine: str
    status: str  # solved | unsolvable | timeout | error
    length: int | None
    bfs_length: int | None
    seconds: float
    problem: str = ""

    @property
    def ok(self) -> bool:
        """A valid plan or a correct proof of unsolvability; optimal engines as short as BFS."""
        if self.problem:
            return False
        if self.status == "unsolvable":
            return self.bfs_length is None
        if self.status != "solved" or self.length is None or self.bfs_length is None:
            return False
        if self.engine in OPTIMAL_ENGINES:
            return self.length == self.bfs_length
        return self.length >= self.bfs_length


@dataclass(frozen=True)
class CheckedAnswer:
    """One engine's answer on a product, after both validations.

    ``status`` is the engine's, or "invalid" when UP's PlanValidator rejected its plan;
    ``valid`` is the replay's verdict on a plan the validator accepted.
    """

    status: str
    seconds: float
    peak_mb: float | None
    plan: tuple[GroundAction, ...] | None
    valid: bool | None
    message: str


def solve_and_check(
    product: ProductProblem,
    model: LearnedModel,
    engine: str,
    timeout: float,
    memory_mb: int | None = None,
) -> CheckedAnswer:
    """Solve a compiled product and validate the plan twice (UP, then replay)."""
    exported = product.exported
    try:
        result = solve(product.problem, engine, timeout=timeout, memory_mb=memory_mb)
    except InvalidPlan as exc:
        return CheckedAnswer("invalid", float("nan"), None, None, False, str(exc))
    if not result.solved:
        return CheckedAnswer(result.status, result.seconds, result.peak_mb, None, None,
                             result.message)
    plan = tuple(plan_to_ground_actions(exported, result.plan))
    init = product.initial_state
    check = replay(model, exported.universe, init, product.automaton, plan,
                   start=product.initial_automaton_state)
    return CheckedAnswer("solved", result.seconds, result.peak_mb, plan, check.accepted,
                         check.failure)


def check_tasks(
    model: LearnedModel,
    universe: Universe,
    init: State,
    tasks: Iterable[Task],
    engines: Sequence[str] = ALL_ENGINES,
    timeout: float = 60.0,
) -> list[EngineOutcome]:
    outcomes = []
    for task in tasks:
        automaton = ltl_to_automaton(task.formula)
        bfs = shortest_plan(model, universe, init, automaton)
        bfs_length = len(bfs.plan) if bfs.plan is not None else None
        product = compile_product(model, universe, init, automaton)
        for engine in engines:
            answer = solve_and_check(product, model, engine, timeout)
            problem = ""
            if answer.status in ("error", "timeout", "memout", "invalid"):
                problem = answer.message
            elif answer.valid is False:
                problem = f"replay: {answer.message}"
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
            solved = sum(o.ok and o.status == "solved" for o in rows)
            unsolvable = sum(o.ok and o.status == "unsolvable" for o in rows)
            wrong = sum(not o.ok for o in rows)
            mean = sum(o.seconds for o in rows) / len(rows)
            lines.append(f"| {family} | {engine} | {len(rows)} | {solved} | {unsolvable} | "
                         f"{wrong} | {mean:.2f} |")
    return "\n".join(lines)
