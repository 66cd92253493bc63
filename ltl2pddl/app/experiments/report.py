"""Reading a sweep: success curves with confidence bands, steps to 90%, the figures.

Every curve point is the mean success rate of a method's greedy policy over the tasks and
seeds of one (domain, family, split), at one count of environment operators: training
operators for the baselines, data-collection operators for ours. The band is a 95%
normal interval over the (task, seed) runs, each run's success rate being one sample.

*Steps to 90%* is the first operator count at which the mean reaches 0.9, ``None`` when
it never does within the sweep's budget (a lower bound is then all one can say: the
sweep's last count). No value between two checkpoints is interpolated.

Two ratios, named apart:

* the *training ratio*: a baseline's training operators to 90% on the training tasks,
  over ours' data operators to 90% on them;
* the *generalisation measure*, as the paper means it: the environment operators each
  method spends to solve every task of a family, the training tasks and the unseen ones,
  at 90% (``generalisation``). Ours pays for its data once and reuses the model; a
  baseline pays its training on each training task and its re-training on each unseen
  one. A task counts as solved at the first checkpoint where its success, averaged over
  the seeds, reaches 90%.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ltl2pddl.errors import InputError

TARGET = 0.9


@dataclass(frozen=True)
class Point:
    steps: int
    mean: float
    low: float
    high: float
    runs: int


def curves(rows: Sequence[Mapping[str, str]]
           ) -> dict[tuple[str, str, str, str], list[Point]]:
    """``(domain, family, split, method) -> points`` sorted by steps."""
    samples: dict[tuple[str, str, str, str], dict[int, list[float]]] = defaultdict(
        lambda: defaultdict(list))
    for row in rows:
        key = (row["domain"], row["family"], row["split"], row["method"])
        samples[key][int(row["steps"])].append(float(row["success_rate"]))
    return {key: _points(by_steps) for key, by_steps in samples.items()}


def _points(by_steps: Mapping[int, Sequence[float]]) -> list[Point]:
    """One point per operator count: the mean of the runs and its 95% normal interval."""
    points = []
    for steps in sorted(by_steps):
        values = by_steps[steps]
        mean = sum(values) / len(values)
        spread = (math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
                  if len(values) > 1 else 0.0)
        half = 1.96 * spread / math.sqrt(len(values))
        points.append(Point(steps, mean, max(0.0, mean - half), min(1.0, mean + half),
                            len(values)))
    return points


def steps_to(points: Sequence[Point], target: float = TARGET) -> int | None:
    return next((p.steps for p in points if p.mean >= target), None)


def summary_table(ours: Sequence[Mapping[str, str]], baselines: Sequence[Mapping[str, str]]
                  ) -> str:
    """Markdown: per domain and family, operators to 90% success for each method on the
    training tasks and on the unseen ones, and each baseline's ratio to ours."""
    ours_curves, base_curves = curves(ours), curves(baselines)
    methods = sorted({k[3] for k in base_curves})
    ours_methods = sorted({k[3] for k in ours_curves})
    header = ["domain", "family"]
    for m in ours_methods:
        header += [f"{m}: data to 90%", f"{m}: unseen, final success"]
    for m in methods:
        header += [f"{m}: training to 90%", f"{m}: unseen, re-training to 90%",
                   f"{m} / ours (training)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    cells = sorted({(k[0], k[1]) for k in (*ours_curves, *base_curves)})
    for domain, family in cells:
        row = [domain, family]
        reference = None
        for m in ours_methods:
            train = ours_curves.get((domain, family, "train", m), [])
            new = ours_curves.get((domain, family, "new", m), [])
            reach = steps_to(train)
            reference = reference if reference is not None else reach
            row += [_count(reach, train), f"{100 * new[-1].mean:.0f}%" if new else "–"]
        for m in methods:
            train = base_curves.get((domain, family, "train", m), [])
            new = base_curves.get((domain, family, "new", m), [])
            reach = steps_to(train)
            ratio = (f"{reach / reference:.1f}x" if reach is not None and reference
                     else f"> {train[-1].steps / reference:.1f}x" if train and reference
                     and reach is None else "–")
            row += [_count(reach, train), _count(steps_to(new), new), ratio]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


@dataclass(frozen=True)
class Spending:
    """What one method spent on the tasks of one (domain, family)."""

    tasks: int
    """Training and unseen tasks."""
    solved: int
    """Of those, how many it solved at 90%."""
    operators: int
    """Environment operators to solve the ``solved`` ones (ours: its data), plus, for a
    baseline, the whole budget of every task it did not solve (then a lower bound)."""
    curve: tuple[tuple[int, int], ...]
    """``(operators, tasks solved)`` points of the cumulative curve."""

    @property
    def complete(self) -> bool:
        return self.solved == self.tasks


def _task_curves(rows: Sequence[Mapping[str, str]]
                 ) -> dict[tuple[str, str, str], dict[tuple[str, str], list[Point]]]:
    """``(domain, family, method) -> {(split, task): points}``, means over seeds."""
    samples: dict[tuple[str, str, str], dict[tuple[str, str], dict[int, list[float]]]] = (
        defaultdict(lambda: defaultdict(lambda: defaultdict(list))))
    for row in rows:
        task = samples[(row["domain"], row["family"], row["method"])][(row["split"],
                                                                       row["task"])]
        task[int(row["steps"])].append(float(row["success_rate"]))
    return {key: {task: _points(by_steps) for task, by_steps in tasks.items()}
            for key, tasks in samples.items()}


def generalisation(ours: Sequence[Mapping[str, str]], baselines: Sequence[Mapping[str, str]]
                   ) -> dict[tuple[str, str, str], Spending]:
    """``(domain, family, method) -> Spending``.

    Ours: at each data budget, the tasks its model solves at 90%; its cost is the budget,
    once, however many tasks. A baseline: each task's first checkpoint at 90% (training
    operators on a training task, re-training operators on an unseen one), summed. The
    baseline is charged only up to that checkpoint, as if it stopped there, and its curve
    takes the tasks cheapest first: the most favourable reading for it."""
    result: dict[tuple[str, str, str], Spending] = {}
    for (domain, family, method), tasks in _task_curves(ours).items():
        budgets = sorted({p.steps for points in tasks.values() for p in points})
        curve = []
        for budget in budgets:
            solved = sum(any(p.steps == budget and p.mean >= TARGET for p in points)
                         for points in tasks.values())
            curve.append((budget, solved))
        best = max((n for _, n in curve), default=0)
        first = next((b for b, n in curve if n == best), 0)
        result[(domain, family, method)] = Spending(len(tasks), best, first, tuple(curve))
    for (domain, family, method), tasks in _task_curves(baselines).items():
        costs, unsolved = [], 0
        for points in tasks.values():
            reach = steps_to(points)
            if reach is None:
                unsolved += points[-1].steps if points else 0
            else:
                costs.append(reach)
        costs.sort()
        curve, total = [(0, 0)], 0
        for i, cost in enumerate(costs, 1):
            total += cost
            curve.append((total, i))
        result[(domain, family, method)] = Spending(len(tasks), len(costs), total + unsolved,
                                                    tuple(curve))
    return result


def generalisation_table(ours: Sequence[Mapping[str, str]],
                         baselines: Sequence[Mapping[str, str]]) -> str:
    """Markdown: per domain and family, the operators each method spends to solve the
    training and the unseen tasks at 90%, and each baseline's total over ours'."""
    spent = generalisation(ours, baselines)
    ours_methods = sorted({m for (_, _, m) in spent if m.startswith("ours")})
    methods = sorted({m for (_, _, m) in spent if not m.startswith("ours")})
    header = ["domain", "family", "tasks"]
    header += [f"{m}: operators to solve them (solved)" for m in ours_methods]
    for m in methods:
        header += [f"{m}: operators to solve them (solved)", f"{m} / ours (all tasks)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for domain, family in sorted({(d, f) for (d, f, _) in spent}):
        mine = [spent.get((domain, family, m)) for m in (*ours_methods, *methods)]
        tasks = max((x.tasks for x in mine if x is not None), default=0)
        row = [domain, family, str(tasks)]
        reference = spent.get((domain, family, ours_methods[0])) if ours_methods else None
        for m in ours_methods:
            row.append(_spending(spent.get((domain, family, m))))
        for m in methods:
            mine_m = spent.get((domain, family, m))
            row += [_spending(mine_m), _ratio(mine_m, reference)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _spending(spending: Spending | None) -> str:
    if spending is None:
        return "–"
    bound = "" if spending.complete else "> "
    return f"{bound}{spending.operators} ({spending.solved}/{spending.tasks})"


def _ratio(baseline: Spending | None, ours: Spending | None) -> str:
    """Totals over all tasks; a lower bound where the baseline left some unsolved, none
    where ours did (its total would then be no bound at all)."""
    if baseline is None or ours is None or not ours.complete or not ours.operators:
        return "–"
    return f"{'' if baseline.complete else '> '}{baseline.operators / ours.operators:.1f}x"


def sensitivity_table(sensitivity: Sequence[Mapping[str, str]],
                      baselines: Sequence[Mapping[str, str]]) -> str:
    """Markdown: the baselines at the reference implementation's settings beside ours
    (the tuned ones), on the same (task, seed) runs: operators to 90% and the success at
    the end of each phase."""
    runs = {(r["domain"], r["family"], r["task"], r["seed"]) for r in sensitivity}
    tuned = [r for r in baselines if (r["domain"], r["family"], r["task"], r["seed"]) in runs]
    every = curves([*tuned, *sensitivity])
    methods = sorted({k[3] for k in every})
    header = ["domain", "family"]
    for m in methods:
        header += [f"{m}: training to 90%", f"{m}: unseen, re-training to 90%"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for domain, family in sorted({(k[0], k[1]) for k in every}):
        row = [domain, family]
        for m in methods:
            train = every.get((domain, family, "train", m), [])
            new = every.get((domain, family, "new", m), [])
            row += [_count(steps_to(train), train), _count(steps_to(new), new)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def timeouts_line(ours: Sequence[Mapping[str, str]]) -> str:
    """How many of our episodes failed because the planner ran out of time: the one
    outcome that depends on the machine's load rather than on the seed."""
    episodes = sum(int(r["episodes"]) for r in ours)
    timeouts = sum(int(r.get("planner_timeouts") or 0) for r in ours)
    return (f"Planner timeouts in our method's episodes: {timeouts} of {episodes} "
            f"({100 * timeouts / max(episodes, 1):.2g}%).")


def twin_agreement(physical: Sequence[Mapping[str, str]],
                   twin: Sequence[Mapping[str, str]]) -> str:
    """Per domain, how many of the PyBullet subset's checkpoints have the twin's outcomes
    on the same task, method and seed, and which do not.

    Comparable are the training checkpoints (the same operators from the same seed) and
    QRM's re-training, which starts from scratch in both. Q-learning re-trains warm, from
    a shorter training in PyBullet than on the twin, so its re-training is left out. Both
    evaluate from the same starts (``seed + i``); the twin runs more episodes, so the
    PyBullet episodes are compared with the twin's first as many, episode by episode
    (rows without per-episode ``outcomes``, from older sweeps, by success rate)."""
    rates = {(r["domain"], r["family"], r["task"], r["method"], r["seed"], r["split"],
              r["steps"]): r for r in twin}
    lines = []
    for domain in dict.fromkeys(r["domain"] for r in physical):
        same, differ = 0, []
        for r in physical:
            if r["domain"] != domain or not (r["split"] == "train" or r["method"] == "qrm"):
                continue
            other = rates.get((domain, r["family"], r["task"], r["method"], r["seed"],
                               r["split"], r["steps"]))
            if other is None:
                continue
            mine, theirs = r.get("outcomes") or "", other.get("outcomes") or ""
            if mine and theirs:
                agree = theirs.startswith(mine)
                shown = f"{mine} in PyBullet, {theirs[:len(mine)]} on the twin"
            else:
                agree = float(r["success_rate"]) == float(other["success_rate"])
                shown = (f"{r['successes']}/{r['episodes']} in PyBullet, "
                         f"{other['successes']}/{other['episodes']} on the twin")
            if agree:
                same += 1
            else:
                differ.append(f"{r['method']} {r['family']} task {r['task']} {r['split']} at "
                              f"{r['steps']}: {shown}")
        line = (f"- {domain}: {same} of {same + len(differ)} comparable checkpoints with the "
                f"twin's outcomes")
        lines.append(line + (f" (not: {'; '.join(differ)})" if differ else ""))
    return ("PyBullet against the twin, same tasks, methods, seed and starts:\n"
            + "\n".join(lines))


def skill_failures_line(rows: Sequence[Mapping[str, str]], where: str) -> str | None:
    """Per domain, the training operators whose skill failed although its precondition
    held (``skill_failures`` at each phase's last checkpoint), of all training operators:
    the failure rate the twin stands for, measured in the runs themselves."""
    last: dict[tuple[str, ...], Mapping[str, str]] = {}
    for r in rows:
        if r.get("skill_failures", "") == "":
            continue
        key = (r["domain"], r["method"], r["family"], r["task"], r["seed"], r["split"])
        if key not in last or int(r["steps"]) >= int(last[key]["steps"]):
            last[key] = r
    if not last:
        return None
    totals: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for (domain, *_), r in last.items():
        totals[domain][0] += int(r["skill_failures"])
        totals[domain][1] += int(r["steps"])
    return (f"Skill failures met by the baselines' training {where}: " + "; ".join(
        f"{domain} {failed} of {operators} operators" for domain, (failed, operators)
        in sorted(totals.items())) + ".")


def counterexample_table(rows: Sequence[Mapping[str, str]]) -> str:
    """Markdown: per method and training budget, how many seeds' greedy behaviour
    satisfied the counter-example, in how many operators against the optimum (BFS over the
    explicit product), and by which routes: where the key is fetched is what the paper's
    sub-optimal QRM route gets wrong."""
    lines = ["| method | training operators | satisfied | operators (mean, per seed) | "
             "optimal | routes (seeds) |", "|---|---|---|---|---|---|"]
    for method, steps in dict.fromkeys((r["method"], r["training_operators"]) for r in rows):
        mine = [r for r in rows if (r["method"], r["training_operators"]) == (method, steps)]
        done = [r for r in mine if r["satisfied"] == "True"]
        lengths = [int(r["operators"]) for r in done]
        mean = f"{sum(lengths) / len(lengths):.1f} ({', '.join(map(str, lengths))})" \
            if lengths else "–"
        routes: dict[str, int] = {}
        for r in done:
            route = _rooms(r.get("route", ""))
            routes[route] = routes.get(route, 0) + 1
        shown = "; ".join(f"{route} ({n})" for route, n in routes.items()) or "–"
        lines.append(f"| {method} | {mine[0]['training_operators']} | {len(done)}/{len(mine)} "
                     f"| {mean} | {mine[0]['optimal']} | {shown} |")
    return "\n".join(lines)


def _rooms(route: str) -> str:
    """``FromTo(r6,r3) FromTo(r3,r2)`` as the rooms walked through, ``r6 r3 r2``; another
    route as it was recorded."""
    import re

    steps = re.findall(r"FromTo\((\w+),(\w+)\)", route)
    if not steps or len(steps) != route.count("("):
        return route
    return " ".join([steps[0][0], *(to for _, to in steps)])


def _count(reach: int | None, points: Sequence[Point]) -> str:
    """The operators to 90%; where never reached, the budget and the success there."""
    if not points:
        return "–"
    last = points[-1]
    return f"{reach}" if reach is not None else f"> {last.steps} ({100 * last.mean:.0f}% there)"


def plot(ours: Sequence[Mapping[str, str]], baselines: Sequence[Mapping[str, str]],
         domain: str, path: Path, physical: Sequence[Mapping[str, str]] = ()) -> Path:
    """The paper's layout for one domain: training curves per family (top row) and
    generalisation curves (bottom row); operators on a symmetric-log axis (linear below
    10, so that the checkpoint at 0 operators is drawn at 0), bands shaded. Rows of
    the PyBullet subset (``physical``) are drawn over the twin's curves, dashed, with
    hollow markers and no band (three tasks and one seed make no interval worth
    shading)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ltl2pddl.ltl.samplers import FAMILIES

    every = {**curves(ours), **curves(baselines)}
    fig, axes = plt.subplots(2, len(FAMILIES), figsize=(5 * len(FAMILIES), 7), squeeze=False)
    for row, split in enumerate(("train", "new")):
        for ax, family in zip(axes[row], FAMILIES, strict=True):
            for (d, f, s, method), points in sorted(every.items()):
                if (d, f, s) != (domain, family, split):
                    continue
                if split == "new" and method.startswith("ours"):
                    # the model is reused: its success on unseen tasks costs no operator
                    ax.axhline(points[-1].mean, ls=":", lw=2, color=_colour(method),
                               label=f"{method}: model reused, 0 new operators")
                    continue
                xs = [p.steps for p in points]
                ax.plot(xs, [p.mean for p in points], marker=".", label=method,
                        color=_colour(method))
                ax.fill_between(xs, [p.low for p in points], [p.high for p in points],
                                color=_colour(method), alpha=0.15)
            for (d, f, s, method), points in sorted(curves(physical).items()):
                if (d, f, s) != (domain, family, split):
                    continue
                label = f"{method} in PyBullet"
                if split == "new" and method.startswith("ours"):
                    ax.axhline(points[-1].mean, ls=(0, (1, 3)), lw=1, color=_colour(method),
                               label=f"{label}: model reused")
                    continue
                ax.plot([p.steps for p in points], [p.mean for p in points],
                        ls="--", marker="o", mfc="none", ms=4, color=_colour(method),
                        label=label)
            _operator_axis(ax)
            ax.set_ylim(-0.02, 1.02)
            ax.axhline(TARGET, color="grey", lw=0.5, ls="--")
            ax.set_title(f"{domain}, {family}: {'training' if split == 'train' else 'unseen'}")
            ax.set_xlabel("environment operators (ours: data collection)"
                          if split == "train" else "re-training operators (ours: none)")
            ax.set_ylabel("greedy success rate")
            ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    axes[1][0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _operator_axis(ax: object) -> None:
    """Operators on a log scale that still shows 0: linear below 10, logarithmic above."""
    ax.set_xscale("symlog", linthresh=10)  # type: ignore[attr-defined]
    ax.set_xlim(left=0)  # type: ignore[attr-defined]


def plot_generalisation(ours: Sequence[Mapping[str, str]],
                        baselines: Sequence[Mapping[str, str]], domain: str,
                        path: Path) -> Path:
    """Per family, tasks solved at 90% (training and unseen together) against the total
    environment operators spent on them (``generalisation``): ours a step per data
    budget, a baseline its tasks cheapest first."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ltl2pddl.ltl.samplers import FAMILIES

    spent = generalisation(ours, baselines)
    fig, axes = plt.subplots(1, len(FAMILIES), figsize=(5 * len(FAMILIES), 3.8), squeeze=False)
    for ax, family in zip(axes[0], FAMILIES, strict=True):
        for (d, f, method), spending in sorted(spent.items()):
            if (d, f) != (domain, family):
                continue
            xs, ys = zip(*spending.curve, strict=True) if spending.curve else ((), ())
            ax.step(xs, ys, where="post", marker=".", color=_colour(method),
                    label=f"{method}: {_spending(spending)}")
            ax.axhline(spending.tasks, color="grey", lw=0.5, ls="--")
        _operator_axis(ax)
        ax.set_title(f"{domain}, {family}: training and unseen tasks")
        ax.set_xlabel("total environment operators (ours: data, once)")
        ax.set_ylabel("tasks solved at 90%")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _colour(method: str) -> str:
    """One colour per method in every panel."""
    return "C0" if method.startswith("ours") else {
        "q-learning": "C1", "qrm": "C2", "q-learning-reference": "C3",
        "qrm-reference": "C4"}.get(method, "C5")


REPORTED = ("ours.csv", "baselines.csv", "counterexample.csv", "sensitivity.csv",
            "physical_ours.csv", "physical_baselines.csv")
"""The CSVs a report is drawn from; each may also be kept gzipped (``<name>.gz``)."""


def read_reported(out: Path, name: str) -> list[dict[str, str]]:
    """The rows of ``out/name``, or of ``out/name.gz`` (how the committed CSVs are kept),
    or none when the part has not run. A file that does not read back as whole rows is
    refused, naming the line: a report drawn from it would be wrong, or crash."""
    import csv
    import gzip
    import io
    import zlib

    path = out / name
    if not path.exists():
        path = out / f"{name}.gz"
        if not path.exists():
            return []
    try:
        data = path.read_bytes()
        if path.suffix == ".gz":
            data = gzip.decompress(data)
        text = data.decode("utf-8")
    except (OSError, EOFError, zlib.error, gzip.BadGzipFile, UnicodeDecodeError) as exc:
        raise InputError(f"{path} cannot be read ({exc}); {_REBUILD}") from None
    rows = list(csv.DictReader(io.StringIO(text, newline="")))
    for number, row in enumerate(rows, start=2):
        if None in row or None in row.values():
            fields = len([v for v in row.values() if v is not None])
            raise InputError(f"{path}, line {number}: not a whole row ({fields} fields, the "
                             f"header {len(rows[0]) if rows else 0}); {_REBUILD}")
    return rows


_REBUILD = ("run the same sweep into the folder again to rebuild it from its job files, "
            "which it checks")


@dataclass(frozen=True)
class Reported:
    """The rows of every CSV a report is drawn from (a part not run: none)."""

    ours: list[dict[str, str]]
    baselines: list[dict[str, str]]
    counterexample: list[dict[str, str]]
    sensitivity: list[dict[str, str]]
    physical_ours: list[dict[str, str]]
    physical_baselines: list[dict[str, str]]

    @classmethod
    def read(cls, out: Path) -> Reported:
        return cls(*(read_reported(out, name) for name in REPORTED))


def write_report(out: Path, domains: Sequence[str]) -> tuple[str, list[Path]]:
    """``summary.md``, one ``<domain>.png`` and one ``<domain>_generalisation.png`` per
    domain with rows, from whichever of the sweep's CSVs ``out`` holds (a part not run yet
    is left out). Runs nothing: ``ltl2pddl experiments --report-only`` is this alone."""
    from ltl2pddl.io.files import atomic_write_text

    rows = Reported.read(out)
    table = summary_text(rows)
    atomic_write_text(out / "summary.md", table + "\n", overwrite=True)
    ours, baselines = rows.ours, rows.baselines
    physical = rows.physical_ours + rows.physical_baselines
    present = {r["domain"] for r in (*ours, *baselines, *physical)}
    figures = []
    for domain in domains:
        if domain in present:
            figures.append(plot(ours, baselines, domain, out / f"{domain}.png", physical))
        if domain in {r["domain"] for r in (*ours, *baselines)}:
            figures.append(plot_generalisation(ours, baselines, domain,
                                               out / f"{domain}_generalisation.png"))
    return table, figures


def summary_text(rows: Reported) -> str:
    """``summary.md``'s text (without its last newline): what the test of the committed
    results compares with the committed summary, without drawing the figures."""
    ours, baselines = rows.ours, rows.baselines
    physical_ours, physical_baselines = rows.physical_ours, rows.physical_baselines
    sensitivity, counter = rows.sensitivity, rows.counterexample
    parts = []
    if ours or baselines:
        parts.append(summary_table(ours, baselines))
        parts.append("Operators to solve every task of a family, training and unseen, at 90% "
                     "(ours: its data, once; a baseline: each task's training or "
                     "re-training up to its first checkpoint at 90%, and the whole budget "
                     "of a task it never solved):\n\n" + generalisation_table(ours, baselines))
    if ours or physical_ours:
        parts.append(timeouts_line(ours + physical_ours))
    if counter:
        parts.append(counterexample_table(counter))
    if sensitivity:
        parts.append("The baselines at the reference implementation's settings (-reference) "
                     "beside ours, on the same tasks and seed:\n\n"
                     + sensitivity_table(sensitivity, baselines))
    if physical_ours or physical_baselines:
        parts.append("In PyBullet (the subset: first tasks of each family, one seed):\n\n"
                     + summary_table(physical_ours, physical_baselines))
    if physical_baselines and baselines:
        parts.append(twin_agreement(physical_baselines, baselines))
    for part, where in ((physical_baselines, "in PyBullet"), (baselines, "on the twins")):
        line = skill_failures_line(part, where)
        if line:
            parts.append(line)
    return "\n\n".join(parts) if parts else "(no finished part of the sweep in this folder)"
