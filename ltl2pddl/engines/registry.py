"""Every planner ltl2pddl can run, in one table, and what each can do.

A row holds what only we know: the name users type, the UP engine behind it, the pip
package that provides it, whether it is a Java program, and the compilations it needs
first. What an engine can do (plan optimally, take action costs, read a problem kind)
is not written here but asked of the engine's UP class, which is what UP itself
consults when it picks engines, so the answers cannot drift from the engines:

* ``optimal(name)`` is ``cls.satisfies(OptimalityGuarantee.SOLVED_OPTIMALLY)``;
* ``takes_action_costs(name)`` is ``cls.supports(kind)`` for the kind that
  ``compile_product(..., costs=...)`` adds: action costs as static integer functions.
  In UP 1.3 pyperplan (either variant) takes no costs at all; Fast Downward, SymK,
  ENHSP and ``ltl2pddl-vi`` take them, and all but ENHSP minimise them optimally.

Nothing here imports unified-planning until a capability is asked for, so the command
line can name planners in ``--help`` and reject a misspelt one at once.
"""

from __future__ import annotations

import difflib
import shutil
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ltl2pddl.errors import EngineError

if TYPE_CHECKING:
    from unified_planning.engines import Engine
    from unified_planning.model import ProblemKind


class PlannerNotAvailable(EngineError):
    """The engine is unknown, or its package is not installed."""


@dataclass(frozen=True)
class EngineSpec:
    """One planner: our name for it and what UP cannot tell us about it."""

    name: str
    up_name: str
    """The engine's name in UP's factory (``OneshotPlanner(name=...)``)."""
    package: str
    """The pip package that provides it, named when it is missing."""
    summary: str
    java: bool = False
    """A JVM program: its memory limit is a heap limit, since the JVM reserves far more
    address space than it uses (see ``forked.java_heap_option``)."""
    forced_compilations: tuple[str, ...] = ()
    """UP ``CompilationKind`` names applied even when the engine claims to support the
    problem; see ``worker`` for why optimal Fast Downward needs the quantifier remover."""
    quantified_params: tuple[tuple[str, str], ...] = ()
    """UP engine parameters for problems with quantified conditions (a learned
    ``¬∃C RoomHasKey(X,C)``); see ``LAMA_APPROXIMATE_NEGATIVE_AXIOMS``."""
    in_process: bool = False
    """The engine honours UP's timeout and bounds its own memory (a state limit), so
    ``solve`` runs it in the caller's process when no memory limit is asked for, without
    even the fork of a call (``forked.run``). Engines that may ignore the timeout or spawn
    processes never do."""


LAMA_APPROXIMATE_NEGATIVE_AXIOMS = (
    "let(hlm,eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),"
    "pref=false,axioms=approximate_negative),cost_type=one),"
    "let(hff,eval_modify_costs(ff(axioms=approximate_negative),cost_type=one),"
    "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
)
"""Fast Downward's ``lama-first`` with both heuristics told ``axioms=approximate_negative``.

FD turns a quantified precondition into axioms, and by default its heuristics compute
how each derived atom can become false exactly, which can explode combinatorially: a
porter domain whose pick needs ``¬∃Q holds(?h,Q)`` (12 rooms, 8 parcels) is not solved
in 100 s, and is solved in 0.24 s with this setting (``ltl2pddl bench axioms`` measures
it). Only the heuristic estimate is relaxed; the search and its plans stay exact. The
config has no spaces because UP's wrapper splits it on whitespace."""


ENGINES: dict[str, EngineSpec] = {
    spec.name: spec
    for spec in (
        EngineSpec("fast-downward", "fast-downward", "up-fast-downward",
                   "Fast Downward, LAMA (satisficing)",
                   quantified_params=(("fast_downward_search_config",
                                       LAMA_APPROXIMATE_NEGATIVE_AXIOMS),)),
        EngineSpec("fast-downward-opt", "fast-downward-opt", "up-fast-downward",
                   "Fast Downward, A* with an admissible heuristic (optimal)",
                   forced_compilations=("QUANTIFIERS_REMOVING",)),
        EngineSpec("symk-opt", "symk-opt", "up-symk", "SymK, symbolic search (optimal)"),
        EngineSpec("enhsp", "enhsp", "up-enhsp", "ENHSP (satisficing, Java)", java=True),
        EngineSpec("pyperplan", "pyperplan", "up-pyperplan",
                   "pyperplan, greedy best-first search (satisficing, no action costs)"),
        EngineSpec("ltl2pddl-vi", "ltl2pddl-vi", "ltl2pddl",
                   "value iteration over the explicit state space (optimal, small problems)",
                   in_process=True),
    )
}
"""Our planners, in the order commands list and benchmark them."""


def names() -> tuple[str, ...]:
    return tuple(ENGINES)


def engine(name: str) -> EngineSpec:
    """The row for ``name``; an unknown name is refused with the nearest valid one."""
    spec = ENGINES.get(name)
    if spec is None:
        close = difflib.get_close_matches(name, list(ENGINES), n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise PlannerNotAvailable(
            f"unknown planner {name!r}{hint}; choose one of {', '.join(ENGINES)}")
    return spec


def engine_class(name: str) -> type[Engine]:
    """The UP engine class behind ``name``; a missing one names the package to install."""
    spec = engine(name)
    from unified_planning.shortcuts import get_environment

    from ltl2pddl.engines.vi.engine import register

    register()
    factory = get_environment().factory
    if spec.up_name not in factory.engines:
        raise PlannerNotAvailable(
            f"planner {name!r} is not installed; install it with `pip install {spec.package}`")
    if spec.java and shutil.which("java") is None:
        raise PlannerNotAvailable(
            f"planner {name!r} runs on Java, and no `java` is on PATH; install a Java "
            f"runtime (17 or later: `apt-get install -y default-jre-headless`)")
    cls: type[Engine] = factory.engine(spec.up_name)
    return cls


def require(name: str) -> EngineSpec:
    """Check, before any work, that ``name`` is known and installed."""
    engine_class(name)
    return engine(name)


def optimal(name: str) -> bool:
    """The engine's plans are optimal for the problem's metric (length or action costs)."""
    from unified_planning.engines import OptimalityGuarantee

    return bool(engine_class(name).satisfies(OptimalityGuarantee.SOLVED_OPTIMALLY))


def supports(name: str, kind: ProblemKind) -> bool:
    return bool(engine_class(name).supports(kind))


def takes_action_costs(name: str) -> bool:
    """The engine reads the action costs that ``compile_product(costs=...)`` writes."""
    return supports(name, priced_product_kind())


def priced_product_kind() -> ProblemKind:
    """What pricing operators adds to a product's kind: a ``MinimizeActionCosts`` metric
    whose costs are static integer functions (``cost-Pick(?x)``)."""
    from unified_planning.model import ProblemKind
    from unified_planning.model.problem_kind_versioning import LATEST_PROBLEM_KIND_VERSION

    kind = ProblemKind(version=LATEST_PROBLEM_KIND_VERSION)
    kind.set_problem_class("ACTION_BASED")
    kind.set_quality_metrics("ACTIONS_COST")
    kind.set_actions_cost_kind("STATIC_FLUENTS_IN_ACTIONS_COST")
    kind.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
    return kind


def optimal_engines() -> tuple[str, ...]:
    """Installed engines whose plans are optimal; missing ones are left out."""
    return tuple(n for n in ENGINES if _installed(n) and optimal(n))


def cost_engines() -> tuple[str, ...]:
    """Installed engines that take action costs."""
    return tuple(n for n in ENGINES if _installed(n) and takes_action_costs(n))


def installed(name: str) -> bool:
    """The engine's package is installed (``name`` must be known)."""
    return _installed(name)


def _installed(name: str) -> bool:
    try:
        engine_class(name)
    except PlannerNotAvailable:
        return False
    return True

