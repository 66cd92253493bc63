"""Learning time against the number of transitions, on one 30-object PDDL problem.

    python examples/learning_scale.py [--walks 1000] [--out out/learning_scale]

Random walks of 100 steps (half of them picking among applicable actions, half among all
groundings, as ``learn --pddl`` does) on ``tests/pddl/transport.pddl`` with 15 towns, two
depots, the hub, two trucks, a cart and nine crates: 30 objects, 1,350 groundings of
``load``. The logic network then learns on the first 1%, 3%, 10%, 30% and 100% of the walks,
each from scratch in this process (torch is imported before the first timing, as a session
that learns more than once has it), and the figures are printed and drawn in
``learning_time.png``. The walks are saved as ``walks.jsonl`` and read back on the next run
(collecting 100,000 transitions takes about 16 s here), so a second run times the learning
only. The learned rules must be the true ones at every size:
one rule per operator with the true effect, whose precondition holds every true condition
and requires (by a failure) none but true ones; the rest is kept for safety (with few walks,
``¬full(v)`` is kept because it held at every load, before a failure shows it required;
``road(to,from)`` always is, since every road goes both ways). The script says so, or
exits 1.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from ltl2pddl.app.bench.pddl_goals import load_test_problems
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.io.pddl_reader import read_pddl_problem

FRACTIONS = (0.01, 0.03, 0.1, 0.3, 1.0)
TRUE_RULES = {  # operator: (precondition, effect)
    "drive": ({"road(from,to)", "parked(t,from)"}, "parked(t,to), ¬parked(t,from)"),
    "load": ({"parked(v,p)", "stored(c,p)", "¬full(v)"}, "aboard(c,v), full(v), ¬stored(c,p)"),
    "unload": ({"parked(v,d)", "aboard(c,v)"}, "stored(c,d), ¬aboard(c,v), ¬full(v)"),
}


def _true(model: LearnedModel) -> bool:
    """One rule per operator, the true effect, every true condition, none but true ones
    required."""
    if sorted(r.operator for r in model.rules) != sorted(TRUE_RULES):
        return False
    for rule in model.rules:
        pre, effect = TRUE_RULES[rule.operator]
        required = {str(lit) for lit in rule.required_precondition}
        if ([str(o.effect) for o in rule.outcomes] != [effect]
                or not required <= pre <= {str(lit) for lit in rule.precondition}):
            return False
    return True


def walks(count: int, out: Path, seed: int) -> Dataset:
    """``count`` walks on the 30-object problem, collected once and kept in ``out``."""
    from skills.pddl.world import random_walk_dataset

    saved = out / "walks.jsonl"
    if saved.exists():
        data = Dataset.load(saved)
        if len(data.trajectories) >= count and data.metadata.get("seed") == seed:
            print(f"read {saved}: {len(data.trajectories)} walks")
            return Dataset(data.universe, data.trajectories[:count], data.metadata)
    problems, _ = load_test_problems()
    generated = problems.transport_problem(15, 9, seed)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{generated.name}.pddl"
        path.write_text(generated.text, encoding="utf-8")
        problem = read_pddl_problem(problems.domain_file("transport"), path)
    started = time.perf_counter()
    data = random_walk_dataset(problem, count, 100, seed=seed, progress=True)
    data.metadata["seed"] = seed
    print(f"collected {len(data)} transitions in {time.perf_counter() - started:.0f} s")
    data.save(saved, overwrite=True)
    return data


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walks", type=int, default=1000, help="walks of 100 steps")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out/learning_scale"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    data = walks(args.walks, args.out, args.seed)
    import torch  # noqa: F401  # imported before the timing: its start-up is not learning

    from learners import learn_model

    print(f"objects: {len(data.universe.objects)}")
    print("| walks | transitions | distinct | learn (s) | rules true | kept for safety |\n"
          "|---|---|---|---|---|---|")
    figures: list[tuple[int, float]] = []
    wrong = False
    for fraction in FRACTIONS:
        part = Dataset(data.universe, data.trajectories[: max(1, round(fraction * args.walks))])
        started = time.perf_counter()
        model = learn_model(part, seed=args.seed, progress=False)
        seconds = time.perf_counter() - started
        true = _true(model)
        kept = [f"{lit} ({r.operator})" for r in model.rules for lit in r.kept_for_safety]
        wrong |= not true
        figures.append((len(part), seconds))
        print(f"| {len(part.trajectories)} | {len(part)} | "
              f"{model.metadata['distinct_transitions']} | {seconds:.1f} | "
              f"{'yes' if true else 'NO'} | {', '.join(kept) or '-'} |", flush=True)
    _plot(figures, args.out / "learning_time.png")
    print(f"\nwrote {args.out / 'learning_time.png'}")
    if wrong:
        print("some rules were not the true ones", file=sys.stderr)
    return 1 if wrong else 0


def _plot(figures: list[tuple[int, float]], target: Path) -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    xs, ys = zip(*figures, strict=True)
    ax.plot(xs, ys, marker="o")
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = matplotlib.ticker.FuncFormatter(lambda value, _: f"{value:,.0f}" if value >= 1
                                            else f"{value:g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_yticks([1, 2, 5, 10, 20, 50, 100])
    ax.set_xlabel("transitions")
    ax.set_ylabel("learning time (s)")
    ax.set_title("Learning on transport, 30 objects (2 CPU cores)")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(target, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
