"""Plans read back: UP plans and PDDL plan files as our ground actions, and the reverse."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from unified_planning.model import Problem
from unified_planning.plans import ActionInstance, SequentialPlan

from ltl2pddl.core.rules import StateIndex
from ltl2pddl.core.symbols import (
    GroundAction,
    State,
)
from ltl2pddl.errors import InputError, UnknownName
from ltl2pddl.io.pddl_writer import ExportedProblem, chosen_outcome


def _lookup(
    up_names: Mapping[str, str], pddl_names: Mapping[str, str], name: str, pddl_only: bool
) -> str | None:
    """Resolve a plan's name: a UP name first, else a PDDL name.

    Unambiguous because the writer only renames to names no UP item has. Plan files
    are case-insensitive PDDL, so they are matched on PDDL names only, lowercased
    (``R1`` in a plan file means PDDL ``r1``, not our object ``R1``).
    """
    if pddl_only:
        return pddl_names.get(name.lower())
    if name in up_names:
        return up_names[name]
    return pddl_names.get(name)


def _ground_action(
    exported: ExportedProblem, action: str, args: Sequence[str], *, pddl_only: bool
) -> GroundAction:
    up_actions = {a: a for a in exported.actions}
    key = _lookup(up_actions, exported.pddl_actions, action, pddl_only)
    if key is None:
        raise UnknownName(f"plan action {action!r} is not an exported action")
    info = exported.actions[key]
    ours = []
    for arg in args:
        obj = _lookup(exported.up_objects, exported.pddl_objects, arg, pddl_only)
        if obj is None:
            raise UnknownName(f"plan object {arg!r} is not an exported object")
        ours.append(obj)
    return GroundAction(info.operator, tuple(ours[: info.arity]))


def plan_to_ground_actions(exported: ExportedProblem, up_plan: Any) -> list[GroundAction]:
    """Our ground actions for a UP plan of the exported problem.

    Accepts plans over the exported UP problem (a UP planner's result) and over a
    problem read back from the written files (PDDL names); effect variables (the
    parameters beyond the rule's arity) are dropped.
    """
    steps = []
    for instance in up_plan.actions:
        if instance.action.name in exported.bookkeeping:
            continue
        args = [p.object().name for p in instance.actual_parameters]
        steps.append(_ground_action(exported, instance.action.name, args, pddl_only=False))
    return steps


_PLAN_STEP = re.compile(r"^\s*(?:\d+(?:\.\d+)?\s*:\s*)?\(\s*([^()\s]+)((?:\s+[^()\s]+)*)\s*\)")


def plan_from_pddl_text(exported: ExportedProblem, text: str) -> list[GroundAction]:
    """Our ground actions for a plan file (``(name arg ...)`` per line, ``;`` comments)."""
    steps = []
    for number, line in enumerate(text.splitlines(), 1):
        body = line.split(";", 1)[0].strip()
        if not body:
            continue
        match = _PLAN_STEP.match(body)
        if match is None:
            raise InputError(f"plan line {number} is not an action: {line!r}")
        action, args = match.group(1), match.group(2).split()
        if exported.pddl_actions.get(action.lower()) in exported.bookkeeping:
            continue
        steps.append(_ground_action(exported, action, args, pddl_only=True))
    return steps


def plan_to_pddl_text(exported: ExportedProblem, up_plan: Any) -> str:
    """A UP plan of the exported problem as a plan file of the written domain.

    The standard format (one ``(action arg ...)`` a line, a ``; cost`` comment), with the
    PDDL names of the written files and every action, the automaton's ``sync-*`` steps
    too, so that any PDDL tool (``PDDLReader().parse_plan``, VAL) reads it against the
    written domain and problem. Our operator names (``FromTo``) are not the file's.
    """
    pddl_action = {up: pddl for pddl, up in exported.pddl_actions.items()}
    pddl_object = {ours: pddl for pddl, ours in exported.pddl_objects.items()}
    lines = []
    for instance in up_plan.actions:
        name = pddl_action.get(instance.action.name)
        if name is None:
            raise UnknownName(f"plan action {instance.action.name!r} is not an exported action")
        args = []
        for parameter in instance.actual_parameters:
            ours = exported.up_objects.get(parameter.object().name)
            if ours is None or ours not in pddl_object:
                raise UnknownName(f"plan object {parameter.object().name!r} is not exported")
            args.append(pddl_object[ours])
        lines.append(f"({' '.join([name, *args])})")
    lines.append(f"; cost = {len(lines)} (unit cost)")
    return "\n".join(lines) + "\n"


def ground_actions_to_up_plan(
    exported: ExportedProblem, actions: Iterable[GroundAction], init: State
) -> SequentialPlan:
    """A plan of the exported problem for our ground actions, e.g. to validate it there.

    Follows the exported semantics from ``init``: per step, the first exported rule
    of the operator whose precondition holds (with its first binding of the effect
    variables), applying its exported outcome.
    """
    by_operator: dict[str, list[str]] = {}
    for up_name, info in exported.actions.items():
        by_operator.setdefault(info.operator, []).append(up_name)
    objects = exported.object_names
    state = init
    instances = []
    for step, ground in enumerate(actions):
        index = StateIndex(state, exported.universe)
        for up_name in by_operator.get(ground.operator, []):
            rule = exported.rules[up_name]
            binding = next(rule.bindings(index, ground), None)
            if binding is None:
                continue
            up_action = exported.problem.action(up_name)
            args = [exported.problem.object(objects[binding[v]]) for v, _ in rule.parameters]
            instances.append(ActionInstance(up_action, args))
            outcome = chosen_outcome(rule)
            assert outcome is not None  # rules without one were not exported
            state = outcome.effect.apply(state, binding)
            break
        else:
            raise InputError(f"step {step}: {ground} is not applicable in the exported model")
    return SequentialPlan(instances)


def up_plan_from_ground_actions(
    problem: Problem, actions: Iterable[GroundAction]
) -> SequentialPlan:
    """A UP plan for the problem the names came from (for ``PlanValidator``)."""
    instances = []
    for ground in actions:
        if not problem.has_action(ground.operator):
            raise UnknownName(
                f"{ground}: problem {problem.name!r} has no action {ground.operator!r}"
            )
        action = problem.action(ground.operator)
        objects = [problem.object(name) for name in ground.args]
        instances.append(ActionInstance(action, objects))
    return SequentialPlan(instances)
