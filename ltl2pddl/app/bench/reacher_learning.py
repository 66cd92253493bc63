"""The paper's Reacher learning experiment in PyBullet: K=100 trajectories executed by the skills.

The paper learns the Reacher's rules from random trajectories and reports two constrained
ones: ``GoToGreen(): pre RedVisited()`` and ``GoToYellow(): pre BlueVisited()``, every other
ball reachable at once. This benchmark repeats that for several ball layouts and, to show
the learner recovers precedences nobody chose by hand, for seeded random precedence DAGs.

Each run collects K random trajectories of at most 100 operators, executed by the arm's
reaching skill (the learned SAC policy by default) in parallel simulators, failed
operators restored; learns the rules; and checks them three ways:

* exact-successor accuracy on 500 held-out transitions from other random starts;
* equivalence with the true semantics: every state the world can produce times every
  grounding, against ``skills.reacher.symbols.reacher_successor``
  (``skills.reacher.checks.disagreements``);
* on the paper's precedences, the rules themselves: exactly the paper's two
  preconditions and none elsewhere (read from the rule objects, not their text).

Runs ``seeds`` ball layouts with the paper's precedences (``--seed`` .. ``--seed+seeds-1``;
layout 0 is ``default``) and ``dags`` random DAGs (``dag-<seed>`` ...). Prints each run's
rules (beside the true ones for a DAG) and a Markdown table, written to
``reacher_learning.md``. The first run's ``model.json`` and ``dataset.jsonl`` go to ``out``
too: with ``--seed 0`` that is the default layout, the model ``ltl2pddl run --domain
reacher`` loads from out/reacher/.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import BenchOptions
from ltl2pddl.app.options import COUNT, WORKERS, quiet_argument
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text
from ltl2pddl.io.model_file import save_model

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.data.dataset import Dataset
    from skills.reacher.layout import Precedences

TABLE = "reacher_learning.md"
OUTPUTS = ("model.json", "dataset.jsonl", TABLE)
HEADER = ("| layout | precedences | transitions | failed operators | held-out accuracy | "
          "states × groundings agreeing | paper rules | collect + learn (s) |\n"
          "|---|---|---|---|---|---|---|---|")


@dataclass(frozen=True)
class ReacherLearningOptions(BenchOptions):
    trajectories: int = 100
    max_steps: int = 100
    held_out_trajectories: int = 10
    held_out: int = 500
    """Transitions of the held-out trajectories the accuracy is measured on."""
    seeds: int = 5
    """Runs on the paper's precedences: ball layouts ``seed`` .. ``seed + seeds - 1``."""
    dags: int = 5
    """Runs on random precedence DAGs: layouts ``dag-<seed>`` .. ``dag-<seed + dags - 1>``."""
    workers: int = 2
    controller: str = "learned"
    out: Path = Path("out/reacher")
    progress: bool = True


QUICK = ReacherLearningOptions(trajectories=8, max_steps=30, held_out_trajectories=2,
                               held_out=60, seeds=1, dags=1)
"""Under a minute on 2 cores (35 s with the learned controller): one paper layout and one
DAG, K = 8 short trajectories."""


@dataclass(frozen=True)
class RunResult:
    layout: str
    precedences: Precedences
    data: Dataset
    model: LearnedModel
    hits: int
    tested: int
    checked: int
    wrong: int
    paper: bool | None
    """Whether the rules are the paper's; ``None`` for a DAG run (not asked)."""
    collect_seconds: float
    learn_seconds: float

    @property
    def passed(self) -> bool:
        return (self.tested > 0 and self.hits == self.tested and self.wrong == 0
                and self.paper is not False)

    def row(self) -> str:
        failed = self.data.metadata.get("failed_steps", sum(not t.changed for t in self.data))
        paper = {True: "yes", False: "no", None: "–"}[self.paper]
        share = 100 * self.hits / self.tested if self.tested else 0.0
        return (f"| {self.layout} | {self.precedences} | {len(self.data)} | {failed} | "
                f"{self.hits}/{self.tested} ({share:.1f}%) | "
                f"{self.checked - self.wrong}/{self.checked} | {paper} | "
                f"{self.collect_seconds:.0f} + {self.learn_seconds:.0f} |")


def layouts(options: ReacherLearningOptions) -> list[tuple[str, int, bool]]:
    """``(layout, seed, paper precedences?)`` of every run, paper layouts first."""
    paper = [("default" if s == 0 else str(s), s, True)
             for s in range(options.seed, options.seed + options.seeds)]
    dags = [(f"dag-{s}", s, False) for s in range(options.seed, options.seed + options.dags)]
    return paper + dags


def precedences_of(layout: str) -> Precedences:
    """What ``ltl2pddl.app.domains.reacher_world`` builds for ``layout``."""
    from ltl2pddl.app.domains import reacher_layout
    from skills.reacher.layout import Precedences

    seed, kind = reacher_layout(layout)
    return Precedences.random(seed) if kind == "random" else Precedences.default()


def collect(layout: str, trajectories: int, max_steps: int, seed: int, workers: int = 2,
            controller: str = "learned", progress: bool = True,
            description: str = "training data") -> Dataset:
    """Random trajectories in the Reacher of ``layout``, ``workers`` simulators."""
    from ltl2pddl.app.domains import reacher_world
    from ltl2pddl.data.collect import collect_parallel

    make_world = functools.partial(reacher_world, layout, controller=controller)
    return collect_parallel(make_world, trajectories, max_steps, seed=seed, workers=workers,
                            progress=progress, description=description)


def learn(data: Dataset, layout: str, seed: int) -> LearnedModel:
    """The rules of ``data``, tagged with the world they hold in (``ltl2pddl run`` checks it)."""
    from learners import learn_model

    model = learn_model(data, seed=seed, progress=False)
    model.metadata["world"] = {"domain": "reacher", "layout": layout, "seed": seed}
    return model


def paper_rule_problems(model: LearnedModel) -> list[str]:
    """How the rules differ from the paper's: one rule per ``GoToX()``, ``GoToGreen()``'s
    precondition exactly ``RedVisited()``, ``GoToYellow()``'s exactly ``BlueVisited()``,
    the others none. Compared as literals of the rule objects; empty when they match."""
    from ltl2pddl.core.rules import LiftedAtom, Literal
    from skills.reacher.layout import COLOURS, Precedences
    from skills.reacher.symbols import goto, visited_atom

    paper = Precedences.default()
    problems = []
    for colour in COLOURS:
        operator = goto(colour).operator
        want = {Literal(LiftedAtom(visited_atom(b).predicate))
                for b in paper.prerequisites(colour)}
        rules = model.rules_for(operator)
        if len(rules) != 1:
            problems.append(f"{operator}() has {len(rules)} rules, not one")
        # what the data required; a GoToX() only ever seen to move the arm keeps ¬AtX()
        # for safety on top (it changes nothing at X either way)
        elif set(rules[0].required_precondition) != want \
                or len(rules[0].required_precondition) != len(want):
            got = ", ".join(map(str, rules[0].required_precondition)) or "(always)"
            expected = ", ".join(sorted(map(str, want))) or "(always)"
            problems.append(f"{operator}(): pre {got} instead of {expected}")
    return problems


def run_one(layout: str, seed: int, paper: bool, options: ReacherLearningOptions) -> RunResult:
    """Collect, learn and check one layout, printing its rules and figures."""
    from ltl2pddl.data.collect import held_out_seed
    from skills.reacher.checks import disagreements, true_rules

    precedences = precedences_of(layout)
    print(f"\n== layout {layout}: {precedences}", flush=True)
    started = time.perf_counter()
    data = collect(layout, options.trajectories, options.max_steps, seed, options.workers,
                   options.controller, options.progress)
    collect_s = time.perf_counter() - started
    print(f"{len(data)} transitions ({data.metadata['failed_steps']} failed operators) from "
          f"{options.trajectories} trajectories in {collect_s:.0f} s with {options.workers} "
          f"workers ({options.controller} controller)", flush=True)
    started = time.perf_counter()
    held = collect(layout, options.held_out_trajectories, options.max_steps,
                   held_out_seed(seed), options.workers, options.controller,
                   options.progress, description="held-out data")
    held_s = time.perf_counter() - started
    test = held.transitions[:options.held_out]

    started = time.perf_counter()
    model = learn(data, layout, seed)
    learn_s = time.perf_counter() - started
    accuracy = model.accuracy(test, data.universe)
    hits = round(accuracy * len(test))
    checked, wrong = disagreements(model, precedences)
    problems = paper_rule_problems(model) if paper else []

    print(f"learned {len(model.rules)} rules in {learn_s:.1f} s:")
    print("  " + model.format_rules().replace("\n", "\n  "))
    if not paper:
        print("true rules:")
        print("  " + "\n  ".join(true_rules(precedences)))
    print(f"held-out: {hits}/{len(test)} exact successors ({100 * accuracy:.1f}%), "
          f"{sum(not t.changed for t in test)} of them failed operators (collected in "
          f"{held_s:.0f} s)")
    print(f"true semantics: {checked - len(wrong)}/{checked} (state, grounding) pairs agree "
          f"over every state the world can produce"
          + ("" if not wrong else f"; first disagreement: {wrong[0][1]} in "
             f"{sorted(map(str, wrong[0][0]))}"))
    if paper:
        print("paper's rules: " + ("yes" if not problems else "NO: " + "; ".join(problems)))
    return RunResult(layout, precedences, data, model, hits, len(test), checked, len(wrong),
                     (not problems) if paper else None, collect_s, learn_s)


def run(options: ReacherLearningOptions = ReacherLearningOptions()) -> int:
    """Every run, then the table; exit 1 unless every run has 100% held-out accuracy, no
    disagreement with the true semantics and, on the paper's precedences, its rules."""
    for name in ("seeds", "dags"):
        if getattr(options, name) < 0:
            raise InputError(f"{name} must be at least 0, got {getattr(options, name)}")
    plan = layouts(options)
    if not plan:
        raise InputError("nothing to run: seeds and dags are both 0")
    out = options.out
    existing = [name for name in OUTPUTS if (out / name).exists()]
    if existing and not options.force:
        raise RefusingToOverwrite(f"{out} already holds {', '.join(existing)}; "
                                  "pass --force to replace them")
    results: list[RunResult] = []
    for layout, seed, paper in plan:
        result = run_one(layout, seed, paper, options)
        if not results:
            result.data.save(out / "dataset.jsonl", overwrite=options.force)
            save_model(result.model, out / "model.json", overwrite=options.force)
            print(f"wrote {out}/model.json and {out}/dataset.jsonl (layout {layout})")
        results.append(result)
    table = "\n".join([HEADER, *(r.row() for r in results)]) + "\n"
    print("\n" + table, end="")
    target = atomic_write_text(out / TABLE, table, overwrite=options.force)
    print(f"wrote {target}")
    passed = sum(r.passed for r in results)
    print(f"{passed}/{len(results)} runs passed")
    return 0 if passed == len(results) else 1


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench reacher-learning`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "reacher-learning", "the Reacher's rules learned in PyBullet "
                "(K=100) for 5 ball layouts with the paper's precedences and 5 "
                "random precedence DAGs, checked against the true semantics: "
                "reacher_learning.md, model.json, dataset.jsonl",
                _main, out="out/reacher")
    p.add_argument("--trajectories", type=COUNT, default=None, help="K (default 100)")
    p.add_argument("--max-steps", type=COUNT, default=None,
                   help="operators per trajectory (default 100)")
    p.add_argument("--seeds", type=arguments.int_range(0, 1000), default=None,
                   help="runs with the paper's precedences, ball layouts --seed, "
                   "--seed+1, ... (default 5)")
    p.add_argument("--dags", type=arguments.int_range(0, 1000), default=None,
                   help="runs with random precedence DAGs dag-<--seed>, ... (default 5)")
    p.add_argument("--workers", type=WORKERS, default=None, help="processes (default 2)")
    p.add_argument("--controller", choices=("learned", "ik"), default=None)
    quiet_argument(p)


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, ReacherLearningOptions(), QUICK))
