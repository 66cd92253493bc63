"""Plan files of any planner, read against the problem they solve, and written back.

The format is the one Fast Downward, LAMA, SymK and VAL share: one ``(action arg ...)`` a
line, ``;`` comments (Fast Downward's ``; cost = 12 (unit cost)``), optionally a time stamp
before and a duration after (``0.000: (drive t1 a b) [1.000]``, as temporal planners and
some IPC tools write them). Names are matched ignoring case, as PDDL's are. A line that
names an unknown action or object, or has the wrong number of arguments, is refused with
its line number and what would be right, so a user can tell a planner's plan of another
problem from a typo.
"""

from __future__ import annotations

import re
from typing import Any

from unified_planning.model import Problem
from unified_planning.plans import ActionInstance, SequentialPlan

from ltl2pddl.errors import InputError
from ltl2pddl.io.atoms import nearest

__all__ = ["PlanFileError", "plan_text", "read_plan_text"]


class PlanFileError(InputError):
    """A plan file's line that does not name an action of the problem as it must."""


_STEP = re.compile(r"^(?:\d+(?:\.\d+)?\s*:\s*)?\(\s*([^()\s]+)((?:\s+[^()\s]+)*)\s*\)"
                   r"(?:\s*\[[^\]]*\])?$")


def read_plan_text(problem: Problem, text: str, source: str = "the plan") -> SequentialPlan:
    """The plan ``text`` as a UP plan of ``problem``; ``source`` names it in errors."""
    actions = {a.name.lower(): a for a in problem.actions}
    objects = {o.name.lower(): o for o in problem.all_objects}
    steps = []
    for number, line in enumerate(text.splitlines(), 1):
        body = line.split(";", 1)[0].strip()
        if not body:
            continue
        match = _STEP.match(body)
        if match is None:
            raise PlanFileError(f"{source}, line {number}: {line.strip()!r} is not a plan step; "
                                f"write one (action arg ...) per line")
        name, args = match.group(1), match.group(2).split()
        action = actions.get(name.lower())
        if action is None:
            raise PlanFileError(f"{source}, line {number}: unknown action {name!r}"
                                f"{nearest(name.lower(), actions)}; the problem's actions: "
                                f"{', '.join(sorted(actions))}")
        if len(args) != len(action.parameters):
            wanted = " ".join(f"?{p.name}" for p in action.parameters) or "no arguments"
            raise PlanFileError(f"{source}, line {number}: {name} takes "
                                f"{len(action.parameters)} argument(s) ({wanted}), got "
                                f"{len(args)}: {body}")
        values = []
        for arg, parameter in zip(args, action.parameters, strict=True):
            obj = objects.get(arg.lower())
            if obj is None:
                raise PlanFileError(f"{source}, line {number}: unknown object {arg!r}"
                                    f"{nearest(arg.lower(), objects)} in {body}")
            if not _is_of(obj.type, parameter.type):
                raise PlanFileError(f"{source}, line {number}: {arg} is a {obj.type}, but "
                                    f"{name}'s ?{parameter.name} takes a {parameter.type}")
            values.append(obj)
        steps.append(ActionInstance(action, values))
    return SequentialPlan(steps, problem.environment)


def _is_of(object_type: Any, wanted: Any) -> bool:
    return bool(object_type == wanted or object_type.is_subtype(wanted))


def plan_text(plan: SequentialPlan, comment: str = "") -> str:
    """``plan`` as a plan file: one ``(action arg ...)`` a line, names as UP has them (a
    problem read from PDDL keeps its PDDL names), and a closing ``;`` comment."""
    lines = [f"({' '.join([step.action.name, *(str(p) for p in step.actual_parameters)])})"
             for step in plan.actions]
    lines.append(f"; {comment}" if comment else f"; {len(plan.actions)} actions")
    return "\n".join(lines) + "\n"
