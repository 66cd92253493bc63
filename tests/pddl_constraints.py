"""Seeded PDDL3 problems with trajectory constraints, over the tests' own domains.

Each problem is a small problem of ``tests/pddl_problems.py`` (its objects, initial state and
goal) with a ``(:constraints ...)`` block added: a random mix of ``sometime``, ``always``,
``at-most-once``, ``sometime-before``, ``sometime-after`` and ``at end`` over fluents that
actions make true *and* false (a constraint over an atom that never changes says little), some
under ``forall`` or ``and``. Random constraints may make a problem unsolvable, and each domain
also gets one problem whose constraints contradict each other or the goal (``contradictory``),
so that both outcomes of UP's route are exercised. The problems are small enough for optimal
Fast Downward to solve or refute each in about a second.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tests.pddl_problems import (
    GeneratedProblem,
    blocks_problem,
    domain_file,
    doors_problem,
    porter_problem,
    transport_problem,
)


@dataclass(frozen=True)
class ConstraintProblem:
    """One problem file's text with its constraints; ``domain`` is the tests' domain name
    (``tests/pddl/<domain>.pddl`` is ``domain_file``)."""

    domain: str
    domain_file: Path
    name: str
    text: str
    constraints: tuple[str, ...]
    contradictory: bool = False
    """Built to have no plan: its constraints cannot all hold together with the goal."""


#: The small problems the constraints are added to: (generator, size arguments).
BASES: dict[str, list[tuple[Callable[..., GeneratedProblem], tuple[int, ...]]]] = {
    "blocks": [(blocks_problem, (3,)), (blocks_problem, (3,)), (blocks_problem, (4,))],
    "porter": [(porter_problem, (2, 1)), (porter_problem, (2, 2)), (porter_problem, (3, 1))],
    "transport": [(transport_problem, (2, 1)), (transport_problem, (3, 1))],
    "doors": [(doors_problem, (3, 1)), (doors_problem, (4, 1)), (doors_problem, (4, 2))],
}
PER_DOMAIN = 6
"""Problems with random constraints per domain (each domain adds one contradictory one)."""

DOMAINS = ("blocks", "porter", "transport", "doors")
"""The tests' domains but lift: UP 1.3's ``Grounder``, which its ``TrajectoryConstraintsRemover``
runs first, fails on lift (``ValueError: list.remove(x)`` in ``_purge_items_list``) because an
action parameter occurs in two static preconditions (``leave``: ``(floor ?f)`` and ``(wants ?p
?f)``), so UP's route could not be compared on it."""


def _objects(text: str, pattern: str) -> list[str]:
    """The names in ``text`` that match ``pattern`` (whole words), sorted, once each."""
    return sorted(set(re.findall(rf"(?<![\w-])(?:{pattern})(?![\w-])", text)))


def _section(text: str, start: str, end: str) -> list[str]:
    """The atoms written between ``start`` and ``end``, e.g. ``(on b2 b1)``."""
    block = text[text.index(start) + len(start):text.index(end)]
    return re.findall(r"\([\w-]+(?: [\w-]+)*\)", block)


def _goal(text: str) -> list[str]:
    return _section(text, "(:goal (and", ")))")


def _init(text: str) -> set[str]:
    return set(_section(text, "(:init", "(:goal"))


# Each domain: the atoms that actions both add and delete, as PDDL text, from the objects.

def _blocks_atoms(text: str) -> list[str]:
    blocks = _objects(text, r"b\d+")
    atoms = ["(hand-empty)"]
    atoms += [f"({p} {b})" for b in blocks for p in ("in-hand", "on-table", "free")]
    atoms += [f"(on {a} {b})" for a in blocks for b in blocks if a != b]
    return atoms


def _porter_atoms(text: str) -> list[str]:
    rooms, parcels = _objects(text, r"room[a-z]"), _objects(text, r"parcel\d+")
    atoms = [f"(robot-in {r})" for r in rooms] + ["(empty left)", "(empty right)"]
    atoms += [f"(lies-in {p} {r})" for p in parcels for r in rooms]
    atoms += [f"(holds {h} {p})" for h in ("left", "right") for p in parcels]
    return atoms


def _transport_atoms(text: str) -> list[str]:
    places = ["hub", *_objects(text, r"depot\d+|town\d+")]
    crates = _objects(text, r"crate\d+")
    atoms = [f"(parked {t} {p})" for t in ("truck1", "truck2") for p in places]
    atoms += [f"(full {v})" for v in ("truck1", "truck2")]
    atoms += [f"(aboard {c} {t})" for c in crates for t in ("truck1", "truck2")]
    atoms += [f"(stored {c} {p})" for c in crates for p in places]
    return atoms


def _doors_atoms(text: str) -> list[str]:
    """Where the robot is, and each key where it lies until taken (a key is never put down,
    so ``key-at`` elsewhere can never hold); ``carries`` and ``locked`` change once."""
    cells, keys = _objects(text, r"cell\d+"), _objects(text, r"key\d+")
    lying = sorted(a for a in _init(text) if a.startswith("(key-at "))
    return ([f"(at {c})" for c in cells] + lying + [f"(carries {k})" for k in keys]
            + [f"(locked {k})" for k in keys])


ATOMS: dict[str, Callable[[str], list[str]]] = {
    "blocks": _blocks_atoms, "porter": _porter_atoms,
    "transport": _transport_atoms, "doors": _doors_atoms,
}

#: Constraints under ``forall``, written for each domain's types.
QUANTIFIED: dict[str, list[str]] = {
    "blocks": ["(forall (?b) (at-most-once (in-hand ?b)))",
               "(forall (?b) (sometime-after (in-hand ?b) (hand-empty)))"],
    "porter": ["(forall (?h ?p) (sometime-after (holds ?h ?p) (empty ?h)))",
               "(forall (?r) (at-most-once (robot-in ?r)))"],
    "transport": ["(forall (?t - truck) (sometime-after (full ?t) (not (full ?t))))",
                  "(forall (?c - cargo ?v - vehicle) (at-most-once (aboard ?c ?v)))"],
    "doors": ["(forall (?c - cell) (at-most-once (at ?c)))",
              "(forall (?k - key) (sometime-before (carries ?k) (not (locked ?k))))"],
}

KINDS = ("sometime", "always", "at-most-once", "sometime-before", "sometime-after", "at end")


def _random_constraint(kind: str, atoms: list[str], init: set[str],
                       rng: random.Random) -> str:
    """A constraint of ``kind`` over random atoms; ``always`` and ``sometime-before`` are
    given atoms false initially, as the others would break them at once (UP's remover
    then raises instead of compiling, which one problem of each domain is enough to show)."""
    a, b = rng.sample(atoms, 2)
    if kind in ("always", "sometime-before"):
        a = rng.choice([x for x in atoms if x not in init])
        b = rng.choice([x for x in atoms if x != a])
    if kind == "always":
        return rng.choice([f"(always (not {a}))", f"(always (or (not {a}) {b}))"])
    if kind == "at end":
        return rng.choice([f"(at end {a})", f"(at end (not {a}))"])
    if kind in ("sometime-before", "sometime-after"):
        return f"({kind} {a} {b})"
    return f"({kind} {a})"


def _contradiction(domain: str, text: str, rng: random.Random) -> list[str]:
    """Constraints that no plan satisfies: a goal atom false at the end (blocks), an atom
    both sometimes and never true (porter), an atom that holds initially never to hold
    (transport: UP's remover refuses it at once), a goal that must come after something
    never true (doors)."""
    goal = rng.choice(_goal(text))
    init = _init(text)
    atoms = ATOMS[domain](text)
    fresh = rng.choice([a for a in atoms if a not in init])
    if domain == "blocks":
        return [f"(at end (not {goal}))"]
    if domain == "porter":
        return [f"(sometime {fresh})", f"(always (not {fresh}))"]
    if domain == "transport":
        return [f"(always (not {rng.choice([a for a in atoms if a in init])}))"]
    return [f"(sometime-before {goal} {fresh})", f"(always (not {fresh}))"]


def _with_constraints(problem: GeneratedProblem, constraints: list[str]) -> str:
    """The problem's text with a ``(:constraints ...)`` block after its goal (and before a
    ``(:metric ...)``, where PDDL3 wants it)."""
    text = problem.text.rstrip()
    assert text.endswith(")")
    block = "  (:constraints\n    " + "\n    ".join(constraints) + ")"
    if "(:metric" in text:
        at = text.index("  (:metric")
        return f"{text[:at]}{block}\n{text[at:]}\n"
    return f"{text[:-1]}\n{block})\n"


def constraint_problems(seed: int = 0) -> list[ConstraintProblem]:
    """``PER_DOMAIN`` problems with random constraints per domain, then one contradictory
    one per domain; the same list for the same ``seed`` on any machine."""
    rng = random.Random(f"constraints-{seed}")
    out: list[ConstraintProblem] = []
    contradictions: list[ConstraintProblem] = []
    for domain in DOMAINS:
        bases = BASES[domain]
        for i in range(PER_DOMAIN + 1):
            make, size = bases[i % len(bases)]
            base = make(*size, 1000 * seed + i)
            atoms = ATOMS[domain](base.text)
            contradictory = i == PER_DOMAIN
            if contradictory:
                constraints = _contradiction(domain, base.text, rng)
            else:
                kinds = rng.sample(KINDS, rng.randint(1, 3))
                constraints = [_random_constraint(k, atoms, _init(base.text), rng)
                               for k in kinds]
                if rng.random() < 0.4:
                    constraints.append(rng.choice(QUANTIFIED[domain]))
                if len(constraints) > 1 and rng.random() < 0.3:
                    constraints = [f"(and {' '.join(constraints[:2])})", *constraints[2:]]
            name = f"{base.name}-c{i}"
            text = _with_constraints(GeneratedProblem(domain, name, base.text.replace(
                f"(problem {base.name})", f"(problem {name})")), constraints)
            problem = ConstraintProblem(domain, domain_file(domain), name, text,
                                        tuple(constraints), contradictory)
            (contradictions if contradictory else out).append(problem)
    return out + contradictions


def up_route(problem: Any) -> Any:
    """UP's own route for a problem with trajectory constraints: its remover, then (when the
    remover left conditional effects, which A* with LM-cut refuses) its conditional-effects
    remover, then optimal Fast Downward; the plan mapped back to ``problem``'s actions, or
    None when the route proves there is none. A remover that finds a constraint broken in
    the initial state raises UPProblemDefinitionError ("PROBLEM NOT SOLVABLE"): no plan."""
    from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
    from unified_planning.engines.compilers import ConditionalEffectsRemover
    from unified_planning.engines.compilers.trajectory_constraints_remover import (
        TrajectoryConstraintsRemover,
    )
    from unified_planning.exceptions import UPProblemDefinitionError
    from unified_planning.shortcuts import OneshotPlanner

    from ltl2pddl.engines.solve import quiet_up

    quiet_up()
    try:
        result = TrajectoryConstraintsRemover().compile(
            problem, CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING)
    except UPProblemDefinitionError as error:
        assert "PROBLEM NOT SOLVABLE" in str(error)
        return None
    compiled = result.problem
    back: list[Callable[..., Any]] = [result.map_back_action_instance]
    if "CONDITIONAL_EFFECTS" in compiled.kind.features:
        flat = ConditionalEffectsRemover().compile(
            compiled, CompilationKind.CONDITIONAL_EFFECTS_REMOVING)
        compiled = flat.problem
        back.insert(0, flat.map_back_action_instance)
    with OneshotPlanner(name="fast-downward-opt") as planner:
        answer = planner.solve(compiled, timeout=60)
    if answer.plan is None:
        # proven, not an engine that refused the problem or ran out of time
        assert answer.status == PlanGenerationResultStatus.UNSOLVABLE_PROVEN, answer.status
        return None
    plan = answer.plan
    for step_back in back:
        plan = plan.replace_action_instances(step_back)
    return plan
