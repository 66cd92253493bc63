"""``solve --pddl``, ``compile`` and ``map-plan``: instructions on any PDDL domain.

A planning user's domain and problem files go in; a plan of THEIR domain comes out
(``solve --pddl``), or the product as PDDL files for any planner binary, with what is needed
to read its plans back (``compile``, then ``map-plan``). A learned model (``--model``) takes
the same route once exported, so the three commands work on it too.

A compiled folder holds:

* ``domain.pddl``, ``problem.pddl``: the product, for Fast Downward's own driver, LAMA, ...;
* ``original-domain.pddl``, ``original-problem.pddl``: the input, as it was given;
* ``task.json``: the instruction (formula, semantics, encoding, goal kept or not) and the
  product's action names (which are sync actions, which domain action each other one is),
  with a schema version.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.reports import automaton_line, no_time_to_plan, state_name
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError, TimeUp
from ltl2pddl.io.files import FileFormatError, RefusingToOverwrite, atomic_write_text, read_text

if TYPE_CHECKING:
    from unified_planning.model import Problem

    from ltl2pddl.compile.instruction import InstructionProduct
    from ltl2pddl.execution.pddl_plan import PlanCheck

TASK_FILE = "task.json"
TASK_SCHEMA = "ltl2pddl-compiled-task"
TASK_VERSION = 1
COMPILE_OUTPUTS = ("domain.pddl", "problem.pddl", "original-domain.pddl",
                   "original-problem.pddl", TASK_FILE)
PLAN_FILE = "plan.txt"

ModelFiles = Callable[[argparse.Namespace], tuple[str, str, str]]
"""For ``--model``: the export of the learned model in the world the options name, as
(domain text, problem text, where it came from)."""


@dataclass(frozen=True)
class Source:
    """The original problem, read, with its text (copied into compiled folders)."""

    problem: Problem
    domain_text: str
    problem_text: str
    label: str


def read_source(args: argparse.Namespace, model_files: ModelFiles) -> Source:
    """``--pddl DOMAIN PROBLEM`` read by UP (a pair that does not match, or a file UP cannot
    read, refused naming the file), or ``--model`` exported and read back the same way."""
    from ltl2pddl.io.pddl_reader import read_pddl_problem, read_pddl_text

    if getattr(args, "pddl", None):
        domain_path = arguments.input_file(args.pddl[0], "--pddl")
        problem_path = arguments.input_file(args.pddl[1], "--pddl")
        problem = read_pddl_problem(domain_path, problem_path)
        return Source(problem, read_text(domain_path), read_text(problem_path),
                      f"{domain_path} + {problem_path}")
    domain_text, problem_text, label = model_files(args)
    return Source(read_pddl_text(domain_text, problem_text, label), domain_text,
                  problem_text, label)


def _compile(args: argparse.Namespace, source: Source,
             deadline: float | None = None) -> InstructionProduct:
    from ltl2pddl.compile.instruction import compile_instruction

    formula = getattr(args, "formula", None)
    seconds = None if deadline is None else max(deadline - time.monotonic(), 0.001)
    return compile_instruction(source.problem, formula, args.semantics, args.encoding,
                               keep_goal=not args.no_goal, deadline=deadline, seconds=seconds)


def _describe(instruction: InstructionProduct) -> None:
    """What is being planned for, before the planner starts."""
    if instruction.user_formula is not None:
        print(f"formula ({instruction.semantics}): {instruction.user_formula}")
    if instruction.constraint_texts:
        print(f"PDDL3 constraints of the problem, compiled as LTLf "
              f"({len(instruction.constraint_texts)}):")
        for text in instruction.constraint_texts:
            print(f"  {text}")
    goal = "kept" if instruction.compiled.kept_goal else "dropped (--no-goal)"
    print(f"{automaton_line(instruction.automaton)}; product {instruction.problem.name} adds "
          f"{instruction.compiled.sync_actions} sync actions; the problem's goal {goal}")


def solve_pddl(args: argparse.Namespace, model_files: ModelFiles) -> int:
    """``ltl2pddl solve --pddl``: plan, check on the original, print and write the plan."""
    from ltl2pddl.engines.status import PlanStatus
    from ltl2pddl.execution.pddl_plan import plan_instruction

    registry.require(args.planner)  # a missing engine is reported before any work
    out = arguments.output_dir(args.out, "--out") if args.out else None
    if out is not None:
        arguments.refuse_existing(out, (PLAN_FILE,), args.force)
    started = time.monotonic()
    deadline = started + args.timeout
    source = read_source(args, model_files)
    try:
        instruction = _compile(args, source, deadline)
    except TimeUp as stop:
        print(f"{args.planner}: timeout after {time.monotonic() - started:.1f} s ({stop})")
        return 3
    _describe(instruction)
    left = deadline - time.monotonic()
    if left <= 0:
        print(no_time_to_plan(args.planner, started, args.timeout))
        return 3
    task = plan_instruction(instruction, args.planner, timeout=left)
    if not task.solved or task.plan is None or task.check is None:
        print(f"{args.planner}: {task.status} after {task.seconds:.1f} s ({task.message})")
        return 1 if task.status is PlanStatus.UNSOLVABLE else 3
    print(f"{args.planner}: plan of {len(task.plan.actions)} actions in {task.seconds:.1f} s")
    _print_checked(instruction, task.plan, task.check)
    if out is not None:
        from ltl2pddl.io.plan_files import plan_text

        atomic_write_text(out / PLAN_FILE, plan_text(task.plan, _cost_comment(instruction,
                                                                             task.plan)),
                          overwrite=args.force)
        print(f"plan written to {out / PLAN_FILE} (a plan of the original domain and problem)")
    return 0


def _print_checked(instruction: InstructionProduct, plan: Any, check: PlanCheck) -> None:
    """The plan in the original actions, with the automaton's state after each."""
    checks = ["valid on the original problem (UP's PlanValidator)",
              "its trace satisfies the instruction (the automaton, run on UP's simulation)"]
    if check.constraints_checked:
        checks.append("the PDDL3 constraints hold on the trace (ltl2pddl's LTLf evaluator: "
                      "UP's validator does not take constraints)")
    print("checked: " + "; ".join(checks))
    accepting = instruction.automaton.accepting
    states = check.automaton_states
    print(f"   {'start':<32} automaton {state_name(instruction.automaton, states[0])}")
    for number, (step, q) in enumerate(zip(plan.actions, states[1:], strict=True), 1):
        text = f"({' '.join([step.action.name, *map(str, step.actual_parameters)])})"
        mark = "  (accepting)" if q in accepting else ""
        print(f"{number:3d}. {text:<32} automaton {state_name(instruction.automaton, q)}{mark}")


def _cost_comment(instruction: InstructionProduct, plan: Any) -> str:
    """Fast Downward's closing line: the plan's cost under the original metric."""
    from unified_planning.model.metrics import MinimizeActionCosts

    metrics = [m for m in instruction.original.quality_metrics
               if isinstance(m, MinimizeActionCosts)]
    if not metrics:
        return f"cost = {len(plan.actions)} (unit cost)"
    from ltl2pddl.execution.pddl_plan import plan_cost

    return f"cost = {plan_cost(instruction.original, plan):g} (general cost)"


def compile_command(args: argparse.Namespace, model_files: ModelFiles) -> int:
    """``ltl2pddl compile``: write the product as PDDL, and what reads its plans back."""
    from unified_planning.io import PDDLWriter

    out = arguments.output_dir(args.out, "--out")
    arguments.refuse_existing(out, COMPILE_OUTPUTS, args.force)
    source = read_source(args, model_files)
    instruction = _compile(args, source)
    _describe(instruction)
    product = instruction.problem
    writer = PDDLWriter(product)
    domain_text, problem_text = writer.get_domain(), writer.get_problem()
    bookkeeping = instruction.compiled.bookkeeping
    actions = {writer.get_pddl_name(a): (None if a.name in bookkeeping else a.name)
               for a in product.actions}
    objects = {writer.get_pddl_name(o): o.name for o in product.all_objects}
    task = {
        "schema": TASK_SCHEMA,
        "version": TASK_VERSION,
        "source": source.label,
        "formula": None if instruction.user_formula is None else str(instruction.user_formula),
        "semantics": args.semantics,
        "encoding": args.encoding,
        "keep_goal": not args.no_goal,
        "constraints": list(instruction.constraint_texts),
        "actions": actions,
        "objects": objects,
    }
    header = f"; ltl2pddl product of {source.label}\n; {instruction.compiled.note}\n"
    out.mkdir(parents=True, exist_ok=True)
    files = {
        "original-domain.pddl": source.domain_text,
        "original-problem.pddl": source.problem_text,
        "domain.pddl": header + domain_text,
        "problem.pddl": header + problem_text,
        TASK_FILE: json.dumps(task, indent=2, sort_keys=True) + "\n",
    }
    for name, text in files.items():  # the task file last: a folder without it is unfinished
        atomic_write_text(out / name, text, overwrite=args.force)
    print(f"written: {out}/domain.pddl and {out}/problem.pddl (the product), "
          f"{out}/{TASK_FILE} and the original files")
    kind = product.kind
    paths = f"{out}/domain.pddl {out}/problem.pddl"
    if kind.has_existential_conditions() or kind.has_universal_conditions():
        # Fast Downward makes axioms of quantified conditions, which LM-cut refuses
        command = (f"fast-downward.py {paths} --search 'astar(blind())' (optimal: the "
                   f"admissible heuristics refuse the axioms Fast Downward makes of quantified "
                   f"conditions), or fast-downward.py --alias lama-first {paths}")
    else:
        command = f"fast-downward.py --alias seq-opt-lmcut {paths}"
    print(f"solve them with any planner, e.g. {command}; then: ltl2pddl map-plan {out} "
          f"sas_plan")
    return 0


@dataclass(frozen=True)
class CompiledTask:
    """A compiled folder's ``task.json``, field by field checked."""

    formula: str | None
    semantics: str
    encoding: str
    keep_goal: bool
    actions: dict[str, str | None]
    objects: dict[str, str]


def read_task(folder: Path) -> CompiledTask:
    """``task.json`` of a folder ``compile`` wrote; another file, or one of another version,
    is refused naming what is wrong."""
    from ltl2pddl.io.validate import as_bool, as_object, as_str, required

    path = folder / TASK_FILE
    if not path.exists():
        raise InputError(f"{folder} has no {TASK_FILE}: it is not a folder that `ltl2pddl "
                         f"compile` wrote (or its writing did not finish)")
    try:
        data = json.loads(read_text(path))
    except json.JSONDecodeError as error:
        raise FileFormatError(f"{path}: not JSON ({error})") from None
    data = as_object(data, TASK_FILE)
    if data.get("schema") != TASK_SCHEMA:
        raise FileFormatError(f"{path}: schema {data.get('schema')!r}, expected {TASK_SCHEMA!r}")
    if data.get("version") != TASK_VERSION:
        raise FileFormatError(f"{path}: version {data.get('version')!r}; this ltl2pddl reads "
                              f"version {TASK_VERSION}: compile the task again")
    formula = required(data, "formula", "")
    if formula is not None:
        formula = as_str(formula, "formula")
    actions = as_object(required(data, "actions", ""), "actions")
    for key, value in actions.items():
        if value is not None:
            as_str(value, f"actions.{key}")
    objects = as_object(required(data, "objects", ""), "objects")
    for key, value in objects.items():
        as_str(value, f"objects.{key}")
    return CompiledTask(formula, as_str(required(data, "semantics", ""), "semantics"),
                        as_str(required(data, "encoding", ""), "encoding"),
                        as_bool(required(data, "keep_goal", ""), "keep_goal"),
                        dict(actions), dict(objects))


def map_plan(args: argparse.Namespace) -> int:
    """``ltl2pddl map-plan DIR PLANFILE``: an outside planner's plan of the compiled files,
    checked on the product and on the original problem, printed in the original actions."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    from ltl2pddl.compile.instruction import compile_instruction
    from ltl2pddl.engines.solve import validate_plan
    from ltl2pddl.execution.pddl_plan import check_original_plan
    from ltl2pddl.io.pddl_reader import read_pddl_problem
    from ltl2pddl.io.plan_files import plan_text, read_plan_text

    folder = Path(args.folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder (give the --out folder of `ltl2pddl "
                         f"compile`)")
    task = read_task(folder)
    plan_path = arguments.input_file(args.plan, "PLANFILE")
    if args.out is not None:
        target = Path(args.out)
        if target.is_dir():
            raise InputError(f"--out {target} is a folder; give the plan file's path")
        if target.exists() and not args.force:
            raise RefusingToOverwrite(f"{target} already exists; pass --force to replace it")
    original = read_pddl_problem(folder / "original-domain.pddl",
                                 folder / "original-problem.pddl")
    product = read_pddl_problem(folder / "domain.pddl", folder / "problem.pddl")
    plan = read_plan_text(product, read_text(plan_path), str(plan_path))
    ok, reason = validate_plan(product, plan)
    if not ok:
        print(f"{plan_path} is not a valid plan of {folder}/domain.pddl and problem.pddl: "
              f"{reason}")
        return 1
    steps = []
    for step in plan.actions:
        name = task.actions.get(step.action.name, "?")
        if name is None:
            continue  # a sync action: the automaton's move
        if name == "?" or not original.has_action(name):
            raise FileFormatError(f"{folder}/{TASK_FILE}: the product's action "
                                  f"{step.action.name!r} has no action of the original problem")
        args_ = [original.object(task.objects.get(p.object().name, p.object().name))
                 for p in step.actual_parameters]
        steps.append(ActionInstance(original.action(name), args_))
    mapped = SequentialPlan(steps, original.environment)
    instruction = compile_instruction(original, task.formula, task.semantics, task.encoding,
                                      keep_goal=task.keep_goal)
    check = check_original_plan(instruction, mapped)
    if not check.valid:
        print(f"{plan_path} mapped back to the original problem is {check.reason}")
        return 1
    print(f"{plan_path}: a valid plan of the product; mapped back, {len(steps)} actions of "
          f"the original problem")
    _print_checked(instruction, mapped, check)
    text = plan_text(mapped, _cost_comment(instruction, mapped))
    if args.out is not None:
        atomic_write_text(args.out, text, overwrite=args.force)
        print(f"plan written to {args.out} (a plan of the original domain and problem)")
    else:
        print(text, end="")
    return 0
