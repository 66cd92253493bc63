"""Reading a sweep: success curves with confidence bands, steps to 90%, the figures.

Every curve point is the mean success rate of a method's greedy policy over the tasks and
seeds of one (domain, family, split), at one count of environment operators: training
operators for the baselines, data-collection operators for ours. The band is a 95%
normal interval over the (task, seed) runs, each run's success rate being one sample.

*Steps to 90%* is the first operator count at which the mean reaches 0.9, ``None`` when
it never does within the sweep's budget (a lower bound is then all one can say: the
sweep's last count). Ours needs no operators on unseen tasks, since its model is reused:
its generalisation figure is 0 when its final model satisfies 90% of them.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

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
    result = {}
    for key, by_steps in samples.items():
        points = []
        for steps in sorted(by_steps):
            values = by_steps[steps]
            mean = sum(values) / len(values)
            spread = (math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
                      if len(values) > 1 else 0.0)
            half = 1.96 * spread / math.sqrt(len(values))
            points.append(Point(steps, mean, max(0.0, mean - half), min(1.0, mean + half),
                                len(values)))
        result[key] = points
    return result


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
                   f"{m} / ours"]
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


def timeouts_line(ours: Sequence[Mapping[str, str]]) -> str:
    """How many of our episodes failed because the planner ran out of time: the one
    outcome that depends on the machine's load rather than on the seed."""
    episodes = sum(int(r["episodes"]) for r in ours)
    timeouts = sum(int(r.get("planner_timeouts") or 0) for r in ours)
    return (f"Planner timeouts in our method's episodes: {timeouts} of {episodes} "
            f"({100 * timeouts / max(episodes, 1):.2g}%).")


def twin_agreement(physical: Sequence[Mapping[str, str]],
                   twin: Sequence[Mapping[str, str]]) -> str:
    """Per domain, how many of the PyBullet subset's checkpoints have the twin's success
    rate on the same task, method and seed, and which do not.

    Comparable are the training checkpoints (the same operators from the same seed) and
    QRM's re-training, which starts from scratch in both. Q-learning re-trains warm, from
    a shorter training in PyBullet than on the twin, so its re-training is left out. The
    twin evaluates more episodes per checkpoint, from the same first starts."""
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
            if float(r["success_rate"]) == float(other["success_rate"]):
                same += 1
            else:
                differ.append(f"{r['method']} {r['family']} task {r['task']} {r['split']} at "
                              f"{r['steps']}: {r['successes']}/{r['episodes']} in PyBullet, "
                              f"{other['successes']}/{other['episodes']} on the twin")
        line = (f"- {domain}: {same} of {same + len(differ)} comparable checkpoints at the "
                f"twin's success rate")
        lines.append(line + (f" (not: {'; '.join(differ)})" if differ else ""))
    return "PyBullet against the twin, same tasks, methods and seed:\n" + "\n".join(lines)


def counterexample_table(rows: Sequence[Mapping[str, str]]) -> str:
    """Markdown: per method, how many seeds' greedy behaviour satisfied the counter-example
    and in how many operators, against the optimum (BFS over the explicit product)."""
    lines = ["| method | training operators | satisfied | operators (mean, per seed) | "
             "optimal |", "|---|---|---|---|---|"]
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == method]
        done = [r for r in mine if r["satisfied"] == "True"]
        lengths = [int(r["operators"]) for r in done]
        mean = f"{sum(lengths) / len(lengths):.1f} ({', '.join(map(str, lengths))})" \
            if lengths else "–"
        lines.append(f"| {method} | {mine[0]['training_operators']} | {len(done)}/{len(mine)} "
                     f"| {mean} | {mine[0]['optimal']} |")
    return "\n".join(lines)


def _count(reach: int | None, points: Sequence[Point]) -> str:
    """The operators to 90%; where never reached, the budget and the success there."""
    if not points:
        return "–"
    last = points[-1]
    return f"{reach}" if reach is not None else f"> {last.steps} ({100 * last.mean:.0f}% there)"


def plot(ours: Sequence[Mapping[str, str]], baselines: Sequence[Mapping[str, str]],
         domain: str, path: Path, physical: Sequence[Mapping[str, str]] = ()) -> Path:
    """The paper's layout for one domain: training curves per family (top row) and
    generalisation curves (bottom row); operators on a log axis, bands shaded. Rows of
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
                xs = [max(p.steps, 1) for p in points]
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
                ax.plot([max(p.steps, 1) for p in points], [p.mean for p in points],
                        ls="--", marker="o", mfc="none", ms=4, color=_colour(method),
                        label=label)
            ax.set_xscale("log")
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


def _colour(method: str) -> str:
    """One colour per method in every panel."""
    return "C0" if method.startswith("ours") else {"q-learning": "C1", "qrm": "C2"}.get(
        method, "C3")


def write_report(out: Path, domains: Sequence[str]) -> tuple[str, list[Path]]:
    """``summary.md`` and one ``<domain>.png`` per domain with rows, from whichever of the
    sweep's CSVs ``out`` holds (a part not run yet is left out)."""
    from ltl2pddl.app.experiments.jobs import read_rows
    from ltl2pddl.io.files import atomic_write_text

    def rows(name: str) -> list[dict[str, str]]:
        return read_rows(out / name) if (out / name).exists() else []

    ours, baselines = rows("ours.csv"), rows("baselines.csv")
    physical_ours, physical_baselines = rows("physical_ours.csv"), rows("physical_baselines.csv")
    parts = []
    if ours or baselines:
        parts.append(summary_table(ours, baselines))
    if ours or physical_ours:
        parts.append(timeouts_line(ours + physical_ours))
    if (out / "counterexample.csv").exists():
        parts.append(counterexample_table(read_rows(out / "counterexample.csv")))
    if physical_ours or physical_baselines:
        parts.append("In PyBullet (the subset: first tasks of each family, one seed):\n\n"
                     + summary_table(physical_ours, physical_baselines))
    if physical_baselines and baselines:
        parts.append(twin_agreement(physical_baselines, baselines))
    table = "\n\n".join(parts) if parts else "(no finished part of the sweep in this folder)"
    atomic_write_text(out / "summary.md", table + "\n", overwrite=True)
    physical = physical_ours + physical_baselines
    present = {r["domain"] for r in (*ours, *baselines, *physical)}
    figures = [plot(ours, baselines, domain, out / f"{domain}.png", physical)
               for domain in domains if domain in present]
    return table, figures
