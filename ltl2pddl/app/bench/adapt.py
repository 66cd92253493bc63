"""``ltl2pddl bench adapt``: models learned from thin data, followed in the world with and
without learning while acting.

Protocol.

* Domains: the tests' PDDL domains (``tests/pddl/``: doors, transport, blocks, porter, lift)
  and Room. A PDDL domain's world is UP's simulator of the true domain (``UPWorld``) on the
  six problems of the seed's suite (``tests/pddl_problems.py``); Room's is the default
  layout with the shortest-path controller (the symbols, not the DQN, are under test).
* Models: for each K in ``walks`` (2, 5, 10), K random walks of 100 steps on each of the
  first three problems (the walks of ``bench learning``: ``pddl_learning.training_data``);
  Room: K random trajectories of 100 operators. Learned by ``lnn`` (ours, safe) and
  ``lnn-unsafe`` (``safe=False``), the one whose thin-data rules miss ``¬locked(k)`` on
  doors and ``¬full(v)`` on transport.
* Tasks: ``tasks`` (50) per domain, task i on problem ``i mod 6``. A PDDL task takes 2 or
  3 atoms (of fluents some action deletes, none true at the start) that a random walk of
  the true world made true: even tasks in the order the walk made them true
  (``F(a & F(b & F c))``), odd ones all at once as at the walk's end (``F(a & b & c)``,
  of the goal's predicates where it has some: a goal like the problem file's). The true
  world can satisfy each, since the walk did. Room's are the paper's sequential family
  over ``At(r)`` from random starts. The same tasks for every model.
* Runs: each model follows the 50 tasks in order (``follow``, Fast Downward, 10 replans at
  most) once without adaptation and once with (``Relearner`` over the model's training
  data; each task starts from the model the task before ended with).
* Figures per domain, learner, K and mode: tasks satisfied; operators executed (failures
  included) and how many the world refused; replans; relearnings and their seconds;
  planning seconds; the last task whose plan the world refused (0: none did); and how many
  refusals came on an operator after it had been relearned (the target: none). Separately,
  relearning one operator on 10,000 transitions (100 walks of 100 steps on the three
  training problems, plus two), warm (the old rule repaired) and cold (the network
  retrained, the operator's old rules removed).

The target (exit 1 if missed): with adaptation, ``lnn-unsafe`` at K = 2 satisfies at least
95% of the tasks on doors and transport, and no refusal follows a relearning of its
operator.
"""

from __future__ import annotations

import argparse
import csv
import io
import random
import statistics
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import BenchOptions
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_text

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.symbols import Atom
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.data.dataset import Dataset
    from ltl2pddl.execution.follow import FollowResult

PDDL_DOMAINS = ("doors", "transport", "blocks", "porter", "lift")
DOMAINS = PDDL_DOMAINS + ("room",)
LEARNERS = ("lnn", "lnn-unsafe")
WALKS = (2, 5, 10)
TARGET_DOMAINS = ("doors", "transport")
TARGET_RATE = 0.95
TIMING_TRANSITIONS = 10_000
TIMING_OPERATORS = {"doors": "pass", "transport": "load", "blocks": "put-on"}
"""The operator relearned on 10,000 transitions per domain (the one thin data get wrong)."""
OUTPUT = "adapt"
FIELDS = ("domain", "learner", "walks", "seed", "adapt", "task", "formula", "accepted",
          "operators", "refused", "replans", "relearns", "relearn_seconds",
          "planning_seconds", "seconds", "events", "failure")


@dataclass(frozen=True)
class AdaptOptions(BenchOptions):
    domains: tuple[str, ...] = DOMAINS
    walks: tuple[int, ...] = WALKS
    learners: tuple[str, ...] = LEARNERS
    tasks: int = 50
    seeds: int = 1
    planner: str = "fast-downward"
    timeout: float = 60.0
    max_replans: int = 10
    timing: bool = True
    """Relearning on 10,000 transitions, timed."""


QUICK = AdaptOptions(domains=TARGET_DOMAINS, walks=(2,), tasks=10, timing=False)
"""doors and transport at K = 2, 10 tasks (about a minute)."""


@dataclass(frozen=True)
class TaskRow:
    """One task followed by one model, with or without adaptation."""

    domain: str
    learner: str
    walks: int
    seed: int
    adapt: bool
    task: int
    formula: str
    accepted: bool
    operators: int
    refused: int
    replans: int
    relearns: int
    relearn_seconds: float
    planning_seconds: float
    seconds: float
    events: str
    """``refused:OP`` and ``relearned:OP`` in the order they happened, ``;``-separated."""
    failure: str


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench adapt`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "adapt", "models learned from thin data (K = 2, 5, 10) followed in the "
                "world with and without learning while acting (50 tasks per domain, quick "
                "10 on doors and transport): adapt.{md,csv}", _main)
    p.add_argument("--domains", nargs="+", choices=DOMAINS, default=None)
    p.add_argument("--walks", nargs="+", type=arguments.int_range(1, 1000), default=None,
                   metavar="K")
    p.add_argument("--learners", nargs="+", choices=LEARNERS, default=None)
    p.add_argument("--tasks", type=arguments.int_range(1, 10_000), default=None)
    p.add_argument("--seeds", type=arguments.int_range(1, 100), default=None,
                   help="seeds --seed, --seed + 1, ... (default 1)")
    p.add_argument("--planner", default=None)
    p.add_argument("--no-timing", action="store_true",
                   help="skip relearning on 10,000 transitions")


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, AdaptOptions(), QUICK,
                              timing=False if args.no_timing else None))


# ------------------------------------------------------------------------------- the run


def run(options: AdaptOptions) -> int:
    from ltl2pddl.engines import registry

    registry.require(options.planner)
    paths = [options.out / f"{OUTPUT}.md", options.out / f"{OUTPUT}.csv"]
    arguments.refuse_existing(options.out, tuple(p.name for p in paths), options.force)
    rows: list[TaskRow] = []
    started = time.perf_counter()
    for seed in range(options.seed, options.seed + options.seeds):
        for domain in options.domains:
            rows += _domain_rows(domain, seed, options)
    timing = _timing(options.seed) if options.timing else []
    text = markdown(rows, timing, options, time.perf_counter() - started)
    print("\n" + text)
    options.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(paths[0], text + "\n", overwrite=options.force)
    atomic_write_text(paths[1], rows_csv(rows), overwrite=options.force)
    print(f"wrote {paths[0]} and {paths[1]}")
    missed = target_missed(rows)
    for line in missed:
        print(f"target missed: {line}")
    return 1 if missed else 0


@dataclass
class _Case:
    """One domain under one seed: its worlds, its tasks, and how to learn a model there."""

    domain: str
    seed: int
    worlds: list[SymbolicWorld]
    tasks: list[tuple[int, str, int | None]]
    """(world index, formula, reset seed) per task."""
    data: Callable[[int], list[Dataset]]

    def close(self) -> None:
        for world in self.worlds:
            world.close()


def _domain_rows(domain: str, seed: int, options: AdaptOptions) -> list[TaskRow]:
    from learners.repair import Relearner

    case = _room_case(seed, options.tasks) if domain == "room" else \
        _pddl_case(domain, seed, options.tasks)
    rows: list[TaskRow] = []
    try:
        for walks in options.walks:
            data = case.data(walks)
            for learner in options.learners:
                model = _learn(data, learner, seed)
                for adapt in (False, True):
                    relearner = Relearner(data, seed=seed) if adapt else None
                    print(f"{domain} seed {seed}, K={walks}, {learner}, "
                          f"{'adapting' if adapt else 'fixed model'}: {len(case.tasks)} tasks",
                          flush=True)
                    rows += _follow_all(case, model, relearner, learner, walks, options)
    finally:
        case.close()
    return rows


def _learn(data: list[Dataset], learner: str, seed: int) -> LearnedModel:
    from learners import learn_model

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a thin model may have no rule for some
        return learn_model(data, seed=seed, safe=learner == "lnn", progress=False)


def _follow_all(case: _Case, model: LearnedModel, relearner: Any, learner: str, walks: int,
                options: AdaptOptions) -> list[TaskRow]:
    from ltl2pddl.execution.follow import follow
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula

    rows = []
    for i, (w, formula, start) in enumerate(case.tasks):
        world = case.worlds[w]
        automaton = ltl_to_automaton(parse_formula(formula, world.universe))
        result = follow(world, model, automaton, options.planner, seed=start,
                        timeout=options.timeout, max_replans=options.max_replans,
                        adapt=relearner)
        if result.model is not None:
            model = result.model
        row = _row(case, learner, walks, relearner is not None, i, formula, result)
        rows.append(row)
        if not row.accepted or row.refused:
            print(f"  task {i}: {'ok' if row.accepted else 'NOT satisfied'}, {row.refused} "
                  f"refused, {row.relearns} relearned  {formula}"
                  + (f"  ({row.failure})" if row.failure else ""), flush=True)
    return rows


def _row(case: _Case, learner: str, walks: int, adapt: bool, i: int, formula: str,
         result: FollowResult) -> TaskRow:
    events = []
    for step in result.steps:
        if not step.success and not step.disturbed:
            events.append(f"refused:{step.action.operator}")
        if adapt and step.contradicts_model:
            events.append(f"relearned:{step.action.operator}")
    return TaskRow(case.domain, learner, walks, case.seed, adapt, i, formula, result.accepted,
                   result.operators, sum(e.startswith("refused") for e in events),
                   result.replans, len(result.revisions),
                   round(sum(r.seconds for r in result.revisions), 4),
                   round(result.planning_seconds, 3), round(result.seconds, 3),
                   ";".join(events), result.failure)


# ------------------------------------------------------------------------------ the cases


def _pddl_case(domain: str, seed: int, tasks: int) -> _Case:
    from ltl2pddl.app.bench.pddl_learning import suite_case, training_data
    from skills.pddl.world import UPWorld

    suite = suite_case(domain, seed)
    worlds: list[SymbolicWorld] = [UPWorld(p.problem) for p in suite.problems]
    chosen: list[tuple[int, str, int | None]] = []
    for i in range(tasks):
        w = i % len(worlds)
        chosen.append((w, walk_task(worlds[w], suite.problems[w].problem,
                                    random.Random(f"adapt-{domain}-{seed}-{i}"), i % 2 == 1),
                       None))
    return _Case(domain, seed, worlds, chosen, lambda k: training_data(suite, seed, k))


def walk_task(world: SymbolicWorld, problem: Any, rng: random.Random, together: bool,
              steps: int = 100, attempts: int = 20) -> str:
    """2 or 3 atoms a random walk of the true world made true, none of them true at the
    start: in the order the walk made them true (``F(a & F(b & F c))``), or, ``together``,
    atoms true at once at the walk's end (``F(a & b & c)``, of the predicates of the problem
    file's goal where the walk made some true: a goal that asks to move several things).
    Satisfiable either way, since the walk satisfied it. A goal of one atom is ``F a``; a
    walk that made too few true (it ended where it began) is followed by another,
    ``attempts`` at most."""
    from ltl2pddl.app.bench.pddl_tasks import deletable_fluents
    from ltl2pddl.io.pddl_reader import goal_atoms_from_up
    from ltl2pddl.ltl.formula import And, Eventually, Prop
    from ltl2pddl.ltl.samplers import sequence

    deletable = deletable_fluents(problem)
    goal = {atom.predicate for atom in goal_atoms_from_up(problem)}
    for _ in range(attempts):
        made, end = _walk(world, rng, steps, deletable)
        if together:  # a goal as the problem file's: its predicates, if the walk made any
            made = [a for a in made if a in end]
            made = [a for a in made if a.predicate in goal] or made
        if together and len(made) == 1:  # one thing to move there (doors: at the cell)
            return str(Eventually(Prop(made[0])))
        if len(made) < 2:
            continue
        picks = [made[j] for j in sorted(rng.sample(range(len(made)), rng.choice((2, 3))
                                                    if len(made) > 2 else 2))]
        if together:
            return str(Eventually(And(tuple(Prop(a) for a in picks))))
        return str(sequence(picks))
    raise InputError(f"{problem.name}: {attempts} random walks of {steps} steps each made "
                     "fewer than two deletable atoms true; no task to draw")


def _walk(world: SymbolicWorld, rng: random.Random, steps: int, deletable: frozenset[str]
          ) -> tuple[list[Atom], frozenset[Atom]]:
    """The atoms of ``deletable`` fluents one random walk made true that were not true at
    the start, in the order it did, and the state it ended in."""
    start = world.reset()
    state = start
    made: list[Atom] = []
    for _ in range(steps):
        actions = world.local_actions()
        if not actions:
            break
        outcome = world.execute(rng.choice(actions))
        made += [a for a in sorted(outcome.state - state, key=str)
                 if a.predicate in deletable and a not in start and a not in made]
        state = outcome.state
    return made, frozenset(state)


def _room_case(seed: int, tasks: int) -> _Case:
    from ltl2pddl.app.domains import room_world
    from ltl2pddl.data.collect import collect_dataset
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula
    from ltl2pddl.ltl.samplers import room_subgoals, sample_tasks

    world = room_world(None, controller="bfs")
    rooms = sorted({o.name for o in world.universe.objects if o.type == "room"})
    sampled = sample_tasks("sequential", room_subgoals(rooms), tasks, seed)
    chosen: list[tuple[int, str, int | None]] = []
    for i, task in enumerate(sampled):
        automaton = ltl_to_automaton(parse_formula(task.text, world.universe))
        start = seed * 100_003 + i
        while automaton.step(automaton.initial, world.reset(seed=start)) in automaton.accepting:
            start += 7919
        chosen.append((0, task.text, start))

    def data(k: int) -> list[Dataset]:
        return [collect_dataset(world, k, 100, seed=seed)]

    return _Case("room", seed, [world], chosen, data)


# ------------------------------------------------------------------------------ timing


def _timing(seed: int) -> list[tuple[str, str, int, float, float, str]]:
    """(domain, operator, transitions, warm s, cold s, change) for relearning one operator
    on 10,000 transitions, from the K = 2 unsafe model."""
    from learners.repair import relearn_operator
    from ltl2pddl.app.bench.pddl_learning import suite_case, training_data
    from ltl2pddl.core.model import LearnedModel
    from skills.pddl.world import random_walk_dataset

    lines = []
    for domain, operator in TIMING_OPERATORS.items():
        suite = suite_case(domain, seed)
        thin = _learn(training_data(suite, seed, 2), "lnn-unsafe", seed)
        per = -(-TIMING_TRANSITIONS // (100 * len(suite.training)))
        data = [random_walk_dataset(p.problem, per, 100, seed=7919 + 1000 * seed + i)
                for i, p in enumerate(suite.training)]
        size = sum(map(len, data))
        t = time.perf_counter()
        warm = relearn_operator(thin, data, operator)
        warm_s = time.perf_counter() - t
        bare = LearnedModel(thin.signature,
                            tuple(r for r in thin.rules if r.operator != operator),
                            thin.metadata)
        t = time.perf_counter()
        relearn_operator(bare, data, operator)
        cold_s = time.perf_counter() - t
        change = "; ".join(map(str, warm.changes)) or "none (the old rule fits)"
        lines.append((domain, operator, size, warm_s, cold_s, change))
        print(f"relearning {domain}'s {operator} on {size:,} transitions: warm {warm_s:.2f} s, "
              f"cold {cold_s:.2f} s", flush=True)
    return lines


# ------------------------------------------------------------------------------ reading


def _groups(rows: Sequence[TaskRow]) -> Iterator[tuple[tuple[str, str, int, bool],
                                                       list[TaskRow]]]:
    keys = dict.fromkeys((r.domain, r.learner, r.walks, r.adapt) for r in rows)
    for key in keys:
        yield key, [r for r in rows if (r.domain, r.learner, r.walks, r.adapt) == key]


def after_relearning(rows: Sequence[TaskRow]) -> int:
    """Refusals on an operator after it was relearned, over the rows in order (one model's
    run through its tasks, one seed at a time)."""
    count = 0
    for seed in dict.fromkeys(r.seed for r in rows):
        relearned: set[str] = set()
        for row in (r for r in rows if r.seed == seed):
            for event in filter(None, row.events.split(";")):
                kind, operator = event.split(":", 1)
                if kind == "relearned":
                    relearned.add(operator)
                elif operator in relearned:
                    count += 1
    return count


def last_refused(rows: Sequence[TaskRow]) -> int:
    """The last task (1-based) in which the world refused an operator; 0: none did."""
    return max((r.task + 1 for r in rows if r.refused), default=0)


def markdown(rows: Sequence[TaskRow], timing: Sequence[tuple[str, str, int, float, float, str]],
             options: AdaptOptions, seconds: float) -> str:
    seeds = f"seed {options.seed}" if options.seeds == 1 else \
        f"seeds {options.seed}-{options.seed + options.seeds - 1}"
    lines = [f"# Learning while acting ({seeds}, {options.tasks} tasks per domain, "
             f"{options.planner}, {seconds / 60:.1f} min)", "",
             "| domain | learner | K | adapt | satisfied | operators | refused | replans | "
             "relearnings | relearn s (mean / max) | planning s | last task refused | "
             "refused after relearning |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (domain, learner, walks, adapt), group in _groups(rows):
        n = len(group)
        ok = sum(r.accepted for r in group)
        relearns = [r.relearn_seconds / r.relearns for r in group if r.relearns]
        timing_cell = (f"{statistics.mean(relearns):.2f} / {max(relearns):.2f}"
                       if relearns else "–")
        lines.append(
            f"| {domain} | {learner} | {walks} | {'yes' if adapt else 'no'} | "
            f"{ok}/{n} ({100 * ok / n:.0f}%) | {sum(r.operators for r in group)} | "
            f"{sum(r.refused for r in group)} | {sum(r.replans for r in group)} | "
            f"{sum(r.relearns for r in group) if adapt else '–'} | "
            f"{timing_cell if adapt else '–'} | "
            f"{sum(r.planning_seconds for r in group):.1f} | {last_refused(group)} | "
            f"{after_relearning(group) if adapt else '–'} |")
    if timing:
        lines += ["", "Relearning one operator on 10,000 transitions (the K = 2 unsafe model; "
                  "warm: the old rule repaired; cold: the network retrained):", "",
                  "| domain | operator | transitions | warm s | cold s | change |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {d} | {op} | {n:,} | {w:.2f} | {c:.2f} | {change} |"
                  for d, op, n, w, c, change in timing]
    return "\n".join(lines)


def target_missed(rows: Sequence[TaskRow]) -> list[str]:
    """What of the target (module doc) the rows miss; empty when met or not measured."""
    missed = []
    for (domain, learner, walks, adapt), group in _groups(rows):
        if domain not in TARGET_DOMAINS or learner != "lnn-unsafe" or walks != 2 or not adapt:
            continue
        rate = sum(r.accepted for r in group) / len(group)
        if rate < TARGET_RATE:
            missed.append(f"{domain}: {100 * rate:.0f}% of the tasks satisfied, not "
                          f"{100 * TARGET_RATE:.0f}%")
        later = after_relearning(group)
        if later:
            missed.append(f"{domain}: {later} refusals after relearning their operator")
    return missed


def rows_csv(rows: Sequence[TaskRow]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, [f.name for f in fields(TaskRow)])
    writer.writeheader()
    writer.writerows(asdict(r) for r in rows)
    return buffer.getvalue()
