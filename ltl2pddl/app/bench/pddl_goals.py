"""Temporal goals on PDDL domains: our product against UP's PDDL3 route and plan4past.

``ltl2pddl bench pddl-goals`` plans for the same tasks on the same PDDL problems along four
routes, every one with an optimal planner, so that plan lengths (costs, where the domain has
a metric) must agree:

* ``ours-single`` / ``ours-parallel``: ``compile_instruction`` with one automaton, or one per
  top-level conjunct run side by side (only for conjunctions: a row otherwise would repeat
  ``ours-single``), solved by ``plan_instruction`` with ``fast-downward-opt``, which checks the
  plan on the original problem;
* ``up-pddl3``: UP's ``TrajectoryConstraintsRemover``, for the tasks PDDL3 says exactly (the
  constraint sets, and conjunctions of ``F p`` over propositional ``p``, which are
  ``sometime p``), then ``fast-downward-opt`` through ``solve`` (its worker compiles the
  remover's conditional effects away);
* ``plan4past``: the PPLTL translation of the sampled instructions (``past_goal``) on the
  constraint-free problems, compiled in plan4past's own venv, then Fast Downward with A* and
  hmax, admissible on plan4past's conditional effects (``plan4past_peer`` says why not LM-cut).

UP's and plan4past's plans are mapped back to the original problem (plan4past keeps the
problem's actions, names and parameters; an action it added would be dropped) and checked by
``check_original_plan`` against the same task compiled by us, so that a wrong plan is a row
``invalid``, never a length.

The tasks. On each problem, sampled instructions of the paper's three families replace the
problem's goal (``keep_goal=False``), as plan4past's goal replaces it; PDDL3 constraint sets
keep it, since constraints restrict the plans for a goal. The repository's test problems and
constraint problems live in ``tests/`` (``pddl_problems.py``, ``pddl_constraints.py``), which a
checkout has and an installed wheel does not: they are loaded from there by file path.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import random
import re
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.options import bench_timeout_argument
from ltl2pddl.core.symbols import Atom
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError, Ltl2pddlError
from ltl2pddl.io.files import atomic_write_text
from ltl2pddl.ltl.formula import And, Eventually, Formula, Or, Prop
from ltl2pddl.ltl.samplers import Family

if TYPE_CHECKING:  # unified-planning is imported by the functions that use it
    from unified_planning.model import Problem
    from unified_planning.plans import SequentialPlan

    from ltl2pddl.app.bench.plan4past_peer import Plan4PastResult
    from ltl2pddl.compile.instruction import InstructionProduct

__all__ = ["FAMILIES", "PDDL3", "ROUTES", "GoalRecord", "GoalTask", "Instance", "agreement",
           "failed", "header", "ipc_instances", "load_test_problems", "markdown",
           "progress_line", "repo_constraint_tasks", "repo_instances", "run",
           "summary", "table", "tasks_for", "write_csv"]

ROUTES = ("ours-single", "ours-parallel", "up-pddl3", "plan4past")
FAMILIES: tuple[Family, ...] = ("sequential", "or_sequential", "recursive")
PDDL3 = "pddl3"
"""The family name of a task that is a set of PDDL3 constraints (the goal kept)."""
PLANNER = "fast-downward-opt"
P4P_ENGINE = "fast-downward"
P4P_SEARCH = "astar(hmax())"
P4P_PLANNER = f"{P4P_ENGINE} {P4P_SEARCH}"
"""plan4past's planner as the table names it: Fast Downward told an admissible search that
reads plan4past's conditional effects itself (``plan4past_peer``'s documented configuration);
``fast-downward-opt`` (LM-cut) would need UP's conditional-effects remover first, which gives
the same lengths many times slower."""
MEMORY_MB = 4096
REPO_SIZES = (0, 2)
"""The problems of each test domain's ``suite``: the small one (index 0) and a medium one."""
IPC_PROBLEMS = 2


# --------------------------------------------------------------------------------------------
# The repository's test problems, loaded by path


def load_test_problems() -> tuple[ModuleType, ModuleType]:
    """``tests/pddl_problems.py`` and ``tests/pddl_constraints.py`` of the checkout this
    package runs from. Package code must not import ``tests`` as a package (an installed
    wheel has none, and another ``tests`` may be on the path), so they are loaded by file,
    ``pddl_problems`` under the name ``tests.pddl_problems`` that ``pddl_constraints``
    imports it by."""
    import ltl2pddl

    folder = Path(ltl2pddl.__file__).resolve().parents[1] / "tests"
    paths = [folder / "pddl_problems.py", folder / "pddl_constraints.py"]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise InputError(f"bench pddl-goals needs the repository's test problems, which an "
                         f"installed package does not have: {', '.join(missing)} not found; "
                         f"run it from a checkout (pip install -e .)")
    return (_load("tests.pddl_problems", paths[0]),
            _load("tests.pddl_constraints", paths[1]))


def _load(name: str, path: Path) -> ModuleType:
    """The module at ``path`` registered as ``name`` (a dataclass needs its module in
    ``sys.modules`` while it is defined); one already loaded from that file is reused."""
    known = sys.modules.get(name)
    if known is not None:
        if Path(getattr(known, "__file__", "") or "").resolve() == path.resolve():
            return known
        raise InputError(f"a module {name} from {getattr(known, '__file__', '?')} is loaded "
                         f"already; bench pddl-goals needs {path}")
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"cannot load {path} as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


# --------------------------------------------------------------------------------------------
# Instances and tasks


@dataclass(frozen=True)
class Instance:
    """A PDDL problem, read by UP, with its texts (plan4past reads the texts)."""

    name: str
    domain: str
    problem: Problem
    domain_text: str
    problem_text: str


@dataclass(frozen=True)
class GoalTask:
    """One task on one instance: a sampled instruction (``formula``, the goal dropped) or a
    set of PDDL3 constraints (in ``problem``, the goal kept)."""

    instance: Instance
    family: str
    text: str
    problem: Problem
    formula: Formula | None = None

    @property
    def keep_goal(self) -> bool:
        return self.family == PDDL3


def _read(domain_text: str, problem_text: str, label: str) -> Problem:
    from ltl2pddl.io.pddl_reader import read_pddl_text

    return read_pddl_text(domain_text, problem_text, label)


def repo_instances(seed: int = 0, sizes: Sequence[int] = REPO_SIZES) -> list[Instance]:
    """The problems ``sizes`` of each test domain's ``suite`` (``ALL_DOMAINS``)."""
    problems, _ = load_test_problems()
    out = []
    for domain in problems.ALL_DOMAINS:
        text = problems.domain_file(domain).read_text(encoding="utf-8")
        generated = problems.suite(domain, seed)
        for index in sizes:
            made = generated[index]
            out.append(Instance(made.name, domain, _read(text, made.text, made.name), text,
                                made.text))
    return out


def repo_constraint_tasks(seed: int = 0, per_domain: int | None = None) -> list[GoalTask]:
    """The constraint problems of ``tests/pddl_constraints.py``, each one task; with
    ``per_domain``, that many random ones of each domain and its contradictory one."""
    _, constraints = load_test_problems()
    kept: dict[str, int] = {}
    out = []
    for case in constraints.constraint_problems(seed):
        if per_domain is not None and not case.contradictory:
            kept[case.domain] = kept.get(case.domain, 0) + 1
            if kept[case.domain] > per_domain:
                continue
        domain_text = case.domain_file.read_text(encoding="utf-8")
        problem = _read(domain_text, case.text, case.name)
        instance = Instance(case.name, case.domain, problem, domain_text, case.text)
        out.append(GoalTask(instance, PDDL3, " ".join(case.constraints), problem))
    return out


def ipc_instances(folder: Path, per_domain: int = IPC_PROBLEMS,
                  note: Callable[[str], None] = print) -> list[Instance]:
    """Each domain folder's ``per_domain`` smallest problems (fewest objects, then the
    shortest file) among those UP reads and that are classical; what is skipped is told
    to ``note`` with the reason."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"--ipc {folder}: no such folder")
    out = []
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        domain_path = sub / "domain.pddl"
        if not domain_path.is_file():
            note(f"skipping {sub.name}: no domain.pddl")
            continue
        domain_text = domain_path.read_text(encoding="utf-8")
        readable = [i for path in sorted(sub.glob("*.pddl")) if path != domain_path
                    for i in [_ipc_instance(sub.name, domain_text, path, note)] if i is not None]
        readable.sort(key=lambda i: (len(i.problem.all_objects), len(i.problem_text)))
        out += readable[:per_domain]
    return out


def _ipc_instance(domain: str, domain_text: str, path: Path, note: Callable[[str], None]
                  ) -> Instance | None:
    """The problem at ``path`` if UP reads it and it is classical, else None (and a note)."""
    from ltl2pddl.compile.instruction import instruction_atoms

    text = path.read_text(encoding="utf-8")
    label = f"{domain}/{path.stem}"
    try:
        problem = _read(domain_text, text, label)
        instruction_atoms(problem)
    except Ltl2pddlError as error:
        note(f"skipping {label}: {error}")
        return None
    return Instance(label, domain, problem, domain_text, text)


def tasks_for(instance: Instance, n: int, seed: int = 0, constraint_sets: int = 0
              ) -> list[GoalTask]:
    """``n`` sampled instructions per family, and ``constraint_sets`` PDDL3 sets of our
    own (``_constraint_sets``), over the instance's subgoal atoms."""
    from ltl2pddl.app.bench.pddl_tasks import sample_pddl_tasks, subgoal_atoms

    atoms = subgoal_atoms(instance.problem, seed)
    if len(atoms) < 2:
        return []
    tasks = [GoalTask(instance, task.family, task.text, instance.problem, task.formula)
             for family in FAMILIES
             for task in sample_pddl_tasks(instance.problem, family, n, seed, atoms)]
    return tasks + _constraint_sets(instance, atoms, constraint_sets, seed)


_CONSTRAINT_SHAPES = ("two sometimes", "sometime-before", "at-most-once")


def _constraint_sets(instance: Instance, atoms: list[Atom], n: int, seed: int
                     ) -> list[GoalTask]:
    """``n`` constraint sets beside the problem's goal, of the shapes in turn: ``sometime a``
    and ``sometime b``; ``sometime a`` with ``sometime-before a b`` (b strictly before a; a
    false initially, else UP's remover and PDDL3 call it unsolvable at once); ``sometime a``,
    ``at-most-once a`` and ``sometime b``."""
    from ltl2pddl.app.bench.pddl_tasks import initial_atoms

    rng = random.Random(f"pddl-goals-constraints-{seed}-{instance.name}")
    initial = initial_atoms(instance.problem)
    later = [a for a in atoms if a not in initial] or atoms
    out = []
    for i in range(n):
        shape = _CONSTRAINT_SHAPES[i % len(_CONSTRAINT_SHAPES)]
        a = rng.choice(later if shape == "sometime-before" else atoms)
        b = rng.choice([x for x in atoms if x != a])
        shapes: dict[str, list[tuple[Any, ...]]] = {
            "two sometimes": [("sometime", a), ("sometime", b)],
            "sometime-before": [("sometime", a), ("sometime-before", a, b)],
            "at-most-once": [("sometime", a), ("at-most-once", a), ("sometime", b)],
        }
        constraints = shapes[shape]
        problem = instance.problem.clone()
        problem.name = f"{instance.problem.name}-c{i}"
        for constraint in constraints:
            problem.add_trajectory_constraint(_up_constraint(problem, constraint))
        text = " ".join(_constraint_text(c) for c in constraints)
        out.append(GoalTask(instance, PDDL3, text, problem))
    return out


def _up_constraint(problem: Problem, constraint: tuple[Any, ...]) -> Any:
    from unified_planning.shortcuts import AtMostOnce, Sometime, SometimeBefore

    kind, *atoms = constraint
    made = {"sometime": Sometime, "sometime-before": SometimeBefore,
            "at-most-once": AtMostOnce}[kind]
    return made(*(_fluent(problem, a) for a in atoms))


def _constraint_text(constraint: tuple[Any, ...]) -> str:
    kind, *atoms = constraint
    return f"({kind} {' '.join(_atom_text(a) for a in atoms)})"


def _atom_text(atom: Atom) -> str:
    return f"({' '.join([atom.predicate, *atom.args])})"


def _fluent(problem: Problem, atom: Atom) -> Any:
    """``atom`` as an expression of ``problem`` (names as UP reports them)."""
    return problem.fluent(atom.predicate)(*(problem.object(a) for a in atom.args))


# --------------------------------------------------------------------------------------------
# Records


@dataclass(frozen=True)
class GoalRecord:
    """One route on one task. ``actions``/``fluents`` are those of the problem the planner
    is handed; ``length`` (and ``cost``, for a problem with an action-cost metric) only for
    a plan that passed the checks; ``agreement`` compares the routes of the task."""

    instance: str
    family: str
    task: str
    route: str
    compile_seconds: float | None
    actions: int | None
    fluents: int | None
    planner: str
    plan_seconds: float | None
    status: str
    length: int | None = None
    cost: float | None = None
    message: str = ""
    agreement: str = ""
    search_seconds: float | None = None
    """The engine's own search time, as Fast Downward prints it (``Search time``): the
    part of ``plan_seconds`` that the encoding's heuristic guidance decides, without the
    process start and the translator, which are the same for every route."""

    @property
    def value(self) -> float | None:
        """What the optimal planners minimise: the cost with a metric, else the length."""
        return self.cost if self.cost is not None else self.length


_SEARCH_TIME = re.compile(r"Search time:\s*([0-9.]+)\s*s")


def search_seconds_of(log: str) -> float | None:
    """The last ``Search time: …s`` of a planner's log (Fast Downward's and SymK's), or
    None when the log has none (another engine, or no search ran)."""
    found = _SEARCH_TIME.findall(log or "")
    return float(found[-1]) if found else None


def _record(task: GoalTask, route: str, planner: str, status: str, **rest: Any) -> GoalRecord:
    values: dict[str, Any] = {"compile_seconds": None, "actions": None, "fluents": None,
                              "plan_seconds": None}
    values.update(rest)
    return GoalRecord(task.instance.name, task.family, task.text, route, planner=planner,
                      status=status, **values)


def _sizes(problem: Problem) -> dict[str, int]:
    return {"actions": len(problem.actions), "fluents": len(problem.fluents)}


def _has_metric(problem: Problem) -> bool:
    return any(m.is_minimize_action_costs() for m in problem.quality_metrics)


def _solved(task: GoalTask, checker: InstructionProduct, plan: SequentialPlan
            ) -> dict[str, Any]:
    """The length (and cost) fields of a checked plan."""
    from ltl2pddl.execution.pddl_plan import checked_problem, plan_cost

    cost = (plan_cost(checked_problem(checker), plan) if _has_metric(task.problem)
            else None)
    return {"length": len(plan.actions), "cost": cost}


def _joined(*notes: str) -> str:
    """A row's notes, the empty ones left out."""
    return "; ".join(note for note in notes if note)


def _short(message: str, limit: int = 160) -> str:
    line = " ".join(message.split())
    return line if len(line) <= limit else line[: limit - 1] + "…"


# --------------------------------------------------------------------------------------------
# Our routes


def _compile(task: GoalTask, encoding: str, timeout: float) -> InstructionProduct:
    from ltl2pddl.compile.instruction import compile_instruction

    semantics = "ltlf" if task.family == PDDL3 else "cosafe"
    return compile_instruction(task.problem, task.formula, semantics, encoding,
                               keep_goal=task.keep_goal, deadline=time.monotonic() + timeout,
                               seconds=timeout)


def _compile_failure(error: Exception) -> str:
    """The status of a compilation that did not finish."""
    from ltl2pddl.compile.automaton import ProductTimeout

    if isinstance(error, ProductTimeout) or "did not finish" in str(error):
        return "timeout"
    return "refused" if isinstance(error, InputError) else "error"


def ours(task: GoalTask, encoding: str, timeout: float
         ) -> tuple[GoalRecord, InstructionProduct | None]:
    """Our route with ``encoding``: compiled, solved and checked on the original problem;
    the product too, which checks the other routes' plans."""
    rows, product = ours_each(task, encoding, timeout, (PLANNER,))
    return rows[0], product


def ours_each(task: GoalTask, encoding: str, timeout: float, planners: Sequence[str]
              ) -> tuple[list[GoalRecord], InstructionProduct | None]:
    """Our route with ``encoding``, compiled once and solved by each of ``planners``."""
    from ltl2pddl.execution.pddl_plan import plan_instruction

    route = f"ours-{encoding}"
    started = time.perf_counter()
    try:
        product = _compile(task, encoding, timeout)
    except Ltl2pddlError as error:
        return [_record(task, route, planner, _compile_failure(error),
                        compile_seconds=time.perf_counter() - started,
                        message=f"compiling: {_short(str(error))}")
                for planner in planners], None
    seconds = time.perf_counter() - started
    rows = []
    for planner in planners:
        planned = plan_instruction(product, planner, timeout, MEMORY_MB)
        extra = (_solved(task, product, planned.plan)
                 if planned.solved and planned.plan is not None else {})
        search = search_seconds_of(planned.result.log) if planned.result else None
        rows.append(_record(task, route, planner, str(planned.status),
                            compile_seconds=seconds, plan_seconds=planned.seconds,
                            message=_short(planned.message), **_sizes(product.problem),
                            search_seconds=search, **extra))
    return rows, product


def _is_conjunction(task: GoalTask) -> bool:
    """Does the parallel encoding apply: is the whole instruction a conjunction?"""
    from ltl2pddl.compile.constraints import constraints_formula
    from ltl2pddl.ltl.conjunction import conjuncts

    try:
        whole = (task.formula if task.formula is not None
                 else constraints_formula(task.problem))
    except InputError:  # a constraint we cannot translate: ours-single says so
        return False
    return whole is not None and len(conjuncts(whole)) >= 2


# --------------------------------------------------------------------------------------------
# UP's PDDL3 route


def sometime_conditions(formula: Formula) -> list[Formula] | None:
    """The conditions ``p`` of a conjunction of ``F p`` with ``p`` propositional (atoms under
    ``&``/``|``): exactly PDDL3's ``sometime p`` each. None for any other formula (a
    sequence over atoms that can become false says more than ``sometime-before``)."""
    parts = formula.operands if isinstance(formula, And) else (formula,)
    out = []
    for part in parts:
        if not (isinstance(part, Eventually) and _propositional(part.operand)):
            return None
        out.append(part.operand)
    return out


def _propositional(formula: Formula) -> bool:
    if isinstance(formula, Prop):
        return True
    return isinstance(formula, And | Or) and all(_propositional(f) for f in formula.operands)


def _condition(problem: Problem, formula: Formula) -> Any:
    from unified_planning.shortcuts import And as UpAnd
    from unified_planning.shortcuts import Or as UpOr

    if isinstance(formula, Prop):
        return _fluent(problem, formula.atom)
    parts = [_condition(problem, f) for f in formula.operands]  # type: ignore[attr-defined]
    return UpAnd(*parts) if isinstance(formula, And) else UpOr(*parts)


def pddl3_problem(task: GoalTask) -> Problem | None:
    """The task as a problem with trajectory constraints, or None if PDDL3 cannot say it
    exactly: the constraint sets as they are; an instruction of ``sometime`` conditions on
    the problem without its goal."""
    from unified_planning.shortcuts import Sometime

    if task.family == PDDL3:
        return task.problem
    assert task.formula is not None
    conditions = sometime_conditions(task.formula)
    if conditions is None:
        return None
    problem = task.problem.clone()
    problem.clear_goals()
    for condition in conditions:
        problem.add_trajectory_constraint(Sometime(_condition(problem, condition)))
    return problem


def up_pddl3(task: GoalTask, problem: Problem | None, checker: InstructionProduct | None,
             timeout: float) -> GoalRecord | None:
    """UP's remover on ``problem`` (``pddl3_problem(task)``), optimal Fast Downward, the
    plan mapped back and checked; None when PDDL3 does not express the task."""
    from unified_planning.engines import CompilationKind
    from unified_planning.engines.compilers.trajectory_constraints_remover import (
        TrajectoryConstraintsRemover,
    )
    from unified_planning.exceptions import UPProblemDefinitionError

    from ltl2pddl.engines.solve import InvalidPlan, quiet_up, solve

    if problem is None:
        return None
    route = "up-pddl3"
    quiet_up()
    started = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            result = TrajectoryConstraintsRemover().compile(
                problem, CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING)
    except UPProblemDefinitionError as error:
        status = "unsolvable" if "NOT SOLVABLE" in str(error) else "refused"
        return _record(task, route, PLANNER, status,
                       compile_seconds=time.perf_counter() - started,
                       message=f"UP's remover: {_short(str(error))}")
    except Exception as error:  # noqa: BLE001 - UP's remover fails in many ways (grounding)
        return _record(task, route, PLANNER, "refused",
                       compile_seconds=time.perf_counter() - started,
                       message=_short(f"UP's remover: {type(error).__name__}: {error}"
                                      f"{_remover_hint(error, problem)}"))
    seconds = time.perf_counter() - started
    compiled = result.problem
    sizes = _sizes(compiled)
    try:
        answer = solve(compiled, PLANNER, timeout, MEMORY_MB)
    except InvalidPlan as error:
        return _record(task, route, PLANNER, "invalid", compile_seconds=seconds,
                       message=_short(str(error)), **sizes)
    if not answer.solved or answer.plan is None:
        return _record(task, route, PLANNER, str(answer.status), compile_seconds=seconds,
                       plan_seconds=answer.seconds, message=_short(answer.message), **sizes)
    plan = answer.plan.replace_action_instances(result.map_back_action_instance)
    return _checked(task, route, PLANNER, checker, plan, compile_seconds=seconds,
                    plan_seconds=answer.seconds, **sizes)


def _remover_hint(error: Exception, problem: Problem) -> str:
    """Why UP's remover refused, where its message does not say."""
    from unified_planning.engines.compilers.trajectory_constraints_remover import (
        TrajectoryConstraintsRemover,
    )

    if isinstance(error, ValueError) and "list.remove" in str(error):
        return (" (UP 1.3's Grounder, which the remover runs first, fails when an action "
                "parameter occurs in two static preconditions)")
    missing = set(problem.kind.features) - set(TrajectoryConstraintsRemover.supported_kind()
                                               .features)
    if missing:
        return f" (it does not support {', '.join(sorted(missing))})"
    return ""


def _checked(task: GoalTask, route: str, planner: str, checker: InstructionProduct | None,
             plan: SequentialPlan, **rest: Any) -> GoalRecord:
    """The row of another route's plan of the original problem: solved only if our check
    of the same task passes."""
    from ltl2pddl.execution.pddl_plan import check_original_plan

    note = rest.pop("message", "")
    if checker is None:
        return _record(task, route, planner, "unchecked", **rest, message=_joined(
            "no product of the task to check the plan with", note))
    check = check_original_plan(checker, plan)
    if not check.valid:
        return _record(task, route, planner, "invalid", **rest, message=_joined(
            _short(f"{len(plan.actions)} steps: {check.reason}"), note))
    return _record(task, route, planner, "solved", message=note, **rest,
                   **_solved(task, checker, plan))


# --------------------------------------------------------------------------------------------
# plan4past


def plan4past(task: GoalTask, checker: InstructionProduct | None, python: Path,
              timeout: float) -> GoalRecord | None:
    """plan4past's compilation (in its venv, killed after ``timeout``), Fast Downward with
    A* and hmax, the plan mapped back and checked; None for a task it does not take (PDDL3
    constraints, or outside ``past_goal``'s fragment)."""
    rows = plan4past_each(task, checker, python, timeout, ((P4P_PLANNER, P4P_SEARCH),))
    return rows[0] if rows else None


P4P_SATISFICING = ("fast-downward", None)
"""plan4past's output planned by LAMA (the engine's own configuration)."""


def plan4past_each(task: GoalTask, checker: InstructionProduct | None, python: Path,
                   timeout: float, searches: Sequence[tuple[str, str | None]]
                   ) -> list[GoalRecord]:
    """plan4past's compilation once, then Fast Downward with each ``(name, search)`` (None:
    the engine's default, LAMA); ``[]`` for a task it does not take."""
    from ltl2pddl.app.bench.plan4past_peer import (
        Plan4PastTimeout,
        compile_with_plan4past,
        past_goal,
    )
    from ltl2pddl.engines.solve import InvalidPlan, solve

    if task.family == PDDL3 or task.formula is None or task.problem.trajectory_constraints:
        return []
    try:
        goal = past_goal(task.formula)
    except InputError:
        return []
    route, instance = "plan4past", task.instance
    started = time.perf_counter()
    try:
        compiled = compile_with_plan4past(python, instance.domain_text, instance.problem_text,
                                          goal, timeout)
        read_from = time.perf_counter()
        problem = _read(compiled.domain_pddl, compiled.problem_pddl, "plan4past's output")
        read = _read_note(compiled, time.perf_counter() - read_from)
    except Plan4PastTimeout as error:
        return [_record(task, route, name, "timeout",
                        compile_seconds=time.perf_counter() - started, message=str(error))
                for name, _ in searches]
    except Ltl2pddlError as error:
        status = "refused" if "failed reading" in str(error) else "error"
        hint = (" (pddl 0.3.1 reads the requirement :action-costs as :action)"
                if status == "refused" and ":action-costs" in instance.domain_text.lower()
                else "")
        return [_record(task, route, name, status,
                        compile_seconds=time.perf_counter() - started,
                        message=_short(_last_line(str(error)), 220) + hint)
                for name, _ in searches]
    sizes = _sizes(problem)
    rows = []
    for name, search in searches:
        params = {"fast_downward_search_config": search} if search else None
        try:
            answer = solve(problem, P4P_ENGINE, timeout, MEMORY_MB, params=params)
        except InvalidPlan as error:
            rows.append(_record(task, route, name, "invalid", compile_seconds=compiled.seconds,
                                message=_short(str(error)), **sizes))
            continue
        if not answer.solved or answer.plan is None:
            rows.append(_record(task, route, name, str(answer.status),
                                compile_seconds=compiled.seconds, plan_seconds=answer.seconds,
                                message=_joined(read, _short(answer.message)), **sizes))
            continue
        plan, dropped = map_plan4past_plan(answer.plan, task.problem)
        note = _joined(read, f"{dropped} plan4past action(s) dropped" if dropped else "")
        rows.append(_checked(task, route, name, checker, plan,
                             compile_seconds=compiled.seconds, plan_seconds=answer.seconds,
                             message=note, search_seconds=search_seconds_of(answer.log),
                             **sizes))
    return rows


READ_NOTE_SECONDS = 1.0
"""From how long a read of plan4past's output is worth a note in the row."""


def _read_note(compiled: Plan4PastResult, seconds: float) -> str:
    """A note on reading plan4past's output into UP when it took long: that time is in
    neither the compile nor the plan column, and it grows with the output's size."""
    if seconds < READ_NOTE_SECONDS:
        return ""
    size = len(compiled.domain_pddl) + len(compiled.problem_pddl)
    return f"UP read its {size / 1e6:.1f} MB output in {seconds:.1f} s"


def _last_line(text: str) -> str:
    """plan4past's failure without the traceback: its first line and its last."""
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[0] if len(lines) < 2 else f"{lines[0]} {lines[1]}"


def map_plan4past_plan(plan: SequentialPlan, original: Problem) -> tuple[SequentialPlan, int]:
    """plan4past's plan in the original problem's actions, and how many steps were dropped.

    plan4past 0.1.0 keeps each action with its name and parameters and only adds
    conditional effects (the problem's objects are its domain's constants here, with the
    same names), so a step maps by name; a step of an action the original does not have
    would be plan4past's own bookkeeping and is dropped (none in 0.1.0)."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    names = {a.name.lower(): a for a in original.actions}
    steps, dropped = [], 0
    for step in plan.actions:
        action = names.get(step.action.name.lower())
        if action is None:
            dropped += 1
            continue
        steps.append(ActionInstance(action, [original.object(p.object().name)
                                             for p in step.actual_parameters]))
    return SequentialPlan(steps), dropped


# --------------------------------------------------------------------------------------------
# The run


def _checker(task: GoalTask, products: Sequence[InstructionProduct | None], timeout: float
             ) -> InstructionProduct | None:
    """A product of the task to check other routes' plans with: ours, or a compilation of
    its own (``auto``) when ours did not finish."""
    for product in products:
        if product is not None:
            return product
    try:
        return _compile(task, "auto", timeout)
    except Ltl2pddlError:
        return None


def run_task(task: GoalTask, timeout: float, python: Path | None,
             progress: Callable[[GoalRecord], None] | None = None) -> list[GoalRecord]:
    """Every route that takes ``task``, then the agreement of their answers."""
    rows: list[GoalRecord] = []

    def add(row: GoalRecord | None) -> None:
        if row is not None:
            rows.append(row)
            if progress is not None:
                progress(row)

    single, product = ours(task, "single", timeout)
    add(single)
    products = [product]
    if _is_conjunction(task):
        parallel, other = ours(task, "parallel", timeout)
        add(parallel)
        products.append(other)
    pddl3 = pddl3_problem(task)
    need_checker = pddl3 is not None or (python is not None and task.family != PDDL3)
    checker = _checker(task, products, timeout) if need_checker else None
    add(up_pddl3(task, pddl3, checker, timeout))
    if python is not None:
        add(plan4past(task, checker, python, timeout))
    verdict = agreement(rows)
    return [replace(r, agreement=verdict) for r in rows]


def run(tasks: Iterable[GoalTask], timeout: float, python: Path | None,
        progress: Callable[[GoalRecord], None] | None = None,
        task_done: Callable[[list[GoalRecord]], None] | None = None) -> list[GoalRecord]:
    """All tasks, one after another (no two planner calls share the machine)."""
    records: list[GoalRecord] = []
    for task in tasks:
        rows = run_task(task, timeout, python, progress)
        records += rows
        if task_done is not None:
            task_done(rows)
    return records


def agreement(rows: Sequence[GoalRecord]) -> str:
    """"yes" when the routes that decided the task (a checked plan, or none exists) agree
    on the optimal value (the length, or the cost with a metric), "no: route=value, ..."
    otherwise, "-" with fewer than two decided routes."""
    decided = [r for r in rows if r.status in ("solved", "unsolvable")]
    if len(decided) < 2:
        return "-"
    answers = {r.route: _value_text(r) for r in decided}
    if len(set(answers.values())) == 1:
        return "yes"
    return "no: " + ", ".join(f"{route}={value}" for route, value in answers.items())


def _value_text(row: GoalRecord) -> str:
    if row.status != "solved" or row.value is None:
        return row.status
    return f"{row.value:g}"


def failed(records: Sequence[GoalRecord]) -> bool:
    """An invalid plan, or two optimal routes that disagree: what makes the exit code 1."""
    return any(r.status == "invalid" or r.agreement.startswith("no") for r in records)


# --------------------------------------------------------------------------------------------
# Output


def _seconds(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def _number(value: int | None) -> str:
    return "–" if value is None else str(value)


def _length(row: GoalRecord) -> str:
    if row.length is None:
        return "–"
    return f"{row.length} (cost {row.cost:g})" if row.cost is not None else str(row.length)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def table(records: Sequence[GoalRecord]) -> str:
    """One row per route and task; the agreement on each task's first row."""
    lines = ["| instance | family | task | route | compile (s) | actions | fluents | planner "
             "| plan (s) | status | length | agree |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    previous: tuple[str, str] | None = None
    for r in records:
        first = (r.instance, r.task) != previous
        previous = (r.instance, r.task)
        status = r.status if r.status == "solved" or not r.message else (
            f"{r.status}: {r.message}")
        lines.append(
            f"| {r.instance if first else ''} | {r.family if first else ''} | "
            f"{_cell(r.task) if first else ''} | {r.route} | {_seconds(r.compile_seconds)} | "
            f"{_number(r.actions)} | {_number(r.fluents)} | {r.planner} | "
            f"{_seconds(r.plan_seconds)} | {_cell(status)} | {_length(r)} | "
            f"{_cell(r.agreement) if first else ''} |")
    return "\n".join(lines)


def summary(records: Sequence[GoalRecord]) -> str:
    """Per route: rows, solved, agreed (of the solved tasks another route decided too),
    unsolvable, timeouts, refused or failed, invalid; median compile and plan seconds."""
    lines = ["| route | rows | solved | agreed | unsolvable | timeout | refused/error | "
             "invalid | median compile (s) | median plan (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for route in ROUTES:
        rows = [r for r in records if r.route == route]
        if not rows:
            continue
        count = {s: sum(r.status == s for r in rows)
                 for s in ("solved", "unsolvable", "timeout", "invalid")}
        other = len(rows) - sum(count.values())
        compared = [r for r in rows if r.status == "solved" and r.agreement != "-"]
        agreed = sum(r.agreement == "yes" for r in compared)
        lines.append(
            f"| {route} | {len(rows)} | {count['solved']} | {agreed}/{len(compared)} | "
            f"{count['unsolvable']} | {count['timeout']} | {other} | {count['invalid']} | "
            f"{_median(r.compile_seconds for r in rows)} | "
            f"{_median(r.plan_seconds for r in rows)} |")
    return "\n".join(lines)


def _median(values: Iterable[float | None]) -> str:
    known = [v for v in values if v is not None]
    return f"{statistics.median(known):.2f}" if known else "–"


def progress_line(r: GoalRecord) -> str:
    """The line printed as a row comes in."""
    detail = f"length {_length(r)}" if r.status == "solved" else r.message[:80]
    return (f"  {r.instance:<26} {r.family:<13} {r.route:<13} {r.status:<10} compile "
            f"{_seconds(r.compile_seconds):>6} s, plan {_seconds(r.plan_seconds):>6} s  "
            f"{detail}")


def header(seed: int, per_family: int, timeout: float, ipc: str | None,
           python: Path | None, seconds: float, quick: bool) -> str:
    """What the run was: its settings and how each route was run, for the report."""
    p4p = (f"plan4past 0.1.0 in its own venv ({python}), planned with {P4P_PLANNER}"
           if python is not None else "plan4past left out (--no-plan4past)")
    return "\n".join([
        f"`ltl2pddl bench pddl-goals{' --quick' if quick else ''}"
        f"{f' --ipc {ipc}' if ipc else ''}`, seed {seed}: {per_family} sampled "
        f"instruction(s) per family and instance, {timeout:g} s per compilation and per "
        f"planner call, {seconds / 60:.1f} min in all.", "",
        f"- ours-single / ours-parallel: compile_instruction (one automaton / one per "
        f"top-level conjunct), {PLANNER}, plans checked on the original problem;",
        f"- up-pddl3: UP's TrajectoryConstraintsRemover, {PLANNER} (its worker removes the "
        f"conditional effects), only for tasks PDDL3 says exactly (constraint sets, "
        f"conjunctions of F p = sometime p);",
        f"- {p4p}; only for the instructions past_goal translates, on problems without "
        f"constraints;",
        "- sampled instructions replace the problem's goal (as plan4past's goal does); "
        "PDDL3 constraint sets (family pddl3) keep it;",
        "- every plan of UP's and plan4past's routes is mapped back to the original "
        "problem and checked against our compilation of the same task; `agree` compares "
        "the optimal lengths (costs, with a metric) of the routes that solved the task or "
        "proved it unsolvable;",
        "- compile (s): our compilation (Spot included), UP's remover, plan4past's own work "
        "inside its venv (not the start of its Python); plan (s): the whole planner call.",
    ])


def markdown(records: Sequence[GoalRecord], header: str) -> str:
    """The whole report: what was run, the summary, the table."""
    tasks = len({(r.instance, r.task) for r in records})
    disagreed = len({(r.instance, r.task) for r in records if r.agreement.startswith("no")})
    invalid = sum(r.status == "invalid" for r in records)
    return "\n".join([
        "# Temporal goals on PDDL domains", "", header, "",
        f"{tasks} tasks, {len(records)} rows; tasks whose routes disagree: {disagreed}; "
        f"invalid plans: {invalid}.", "",
        "## Summary", "", summary(records), "",
        "## Rows", "", table(records), ""])


def write_csv(records: Sequence[GoalRecord], path: Path) -> Path:
    """The records, a row each (the columns are GoalRecord's fields), written atomically."""
    import io

    from ltl2pddl.io.files import atomic_write_text

    buffer = io.StringIO()
    writer = csv.writer(buffer)
    names = [f.name for f in fields(GoalRecord)]
    writer.writerow(names)
    for r in records:
        writer.writerow(["" if getattr(r, n) is None else getattr(r, n) for n in names])
    return atomic_write_text(path, buffer.getvalue(), overwrite=True)


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench pddl-goals`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "pddl-goals", "temporal goals on PDDL domains: our product "
                "(one automaton or one per conjunct) against UP's PDDL3 route and "
                "plan4past, all with optimal planners, every plan checked on the "
                "original problem: pddl_goals.{md,csv}", _main)
    p.add_argument("--ipc", default=None, metavar="DIR",
                   help="also each domain folder of DIR (domain.pddl and problems), its "
                   "two smallest problems (quick: one)")
    p.add_argument("--tasks", type=arguments.int_range(1, 100), default=None,
                   help="sampled instructions per family and instance, and constraint "
                   "sets per IPC problem (default 3, quick 1)")
    p.add_argument("--no-plan4past", action="store_true",
                   help="leave plan4past out (it needs its own venv, built from PyPI "
                   "under --out on first use)")
    bench_timeout_argument(p, "seconds per compilation and per planner call")


def _main(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench.plan4past_peer import ensure_venv

    out = common.out_dir(args)
    names = ("pddl_goals.md", "pddl_goals.csv")
    arguments.refuse_existing(out, names, args.force)
    registry.require(PLANNER)
    timeout = common.timeout(args)
    per_family = args.tasks or (1 if args.quick else 3)
    started = time.perf_counter()
    print("reading the problems and sampling the tasks", flush=True)
    instances = repo_instances(args.seed, (0,) if args.quick
                                          else REPO_SIZES)
    tasks = [t for i in instances for t in tasks_for(i, per_family, args.seed)]
    tasks += repo_constraint_tasks(args.seed, 1 if args.quick else None)
    if args.ipc is not None:
        ipc = ipc_instances(Path(args.ipc), 1 if args.quick
                                       else IPC_PROBLEMS)
        tasks += [t for i in ipc for t in tasks_for(i, per_family, args.seed,
                                                                  constraint_sets=per_family)]
    python = None
    if not args.no_plan4past:
        python = ensure_venv(out)
        print(f"plan4past runs in its own venv: {python}", flush=True)
    print(f"{len(tasks)} tasks ({per_family} per family and instance, and the PDDL3 "
          f"constraint sets), {timeout:g} s per compilation and per planner call; routes "
          f"{', '.join(ROUTES)}", flush=True)

    def show(r: GoalRecord) -> None:
        print(progress_line(r), flush=True)

    def done(rows: list[GoalRecord]) -> None:
        if rows:
            print(f"    agree: {rows[0].agreement}", flush=True)

    records = run(tasks, timeout, python, show, done)
    head = header(args.seed, per_family, timeout, args.ipc, python,
                               time.perf_counter() - started, args.quick)
    text = markdown(records, head)
    atomic_write_text(out / names[0], text, overwrite=True)
    write_csv(records, out / names[1])
    print("\n" + text + f"\nwrote {out / names[0]}, {out / names[1]}")
    return 1 if failed(records) else 0
