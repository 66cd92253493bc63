"""How reliable the Reacher's GoTo skills are: single reaches and chains of five visits.

A trial is judged by the world's own test: the operator succeeded, i.e. the labels after
it are exactly its effect (the ball visited, the fingertip stopped at it, at no other).

- Single reaches: ``trials`` random (start pose, target ball) pairs over ``layouts``
  random ball layouts (world seeds 0, 1, ...), without precedences so that every ball
  counts: this measures the controller, not the rules.
- Chains: from a random start, all five balls in a random order that respects the
  paper's precedences (green after red, yellow after blue); a chain succeeds if all five
  visits do. Each visit starts where the previous one stopped, so this is the skills as
  a plan uses them.

Both controllers on the same trials (``compare_controllers``; ``python -m
skills.reacher.evaluation``, which exits 1 if the learned policy misses 97% of single
reaches or 95% of chains), measured on this machine with the shipped policy::

    learned (SAC+HER):
      single reaches: 200/200 succeeded (100.0%) over 10 layouts
        control steps mean 36.2, max 240 (0.60 s, 4.00 s simulated); 7.8 ms wall per reach
        3 reaches ran to the step limit without settling
      chains of five: 50/50 succeeded (100.0%) over 10 layouts, 250/250 visits
        control steps per chain mean 169.4, max 388; 36.4 ms wall per chain
        2 visits ran to the step limit without settling
    IK + PD fallback:
      single reaches: 200/200 succeeded (100.0%) over 10 layouts
        control steps mean 46.8, max 78 (0.78 s, 1.30 s simulated); 7.3 ms wall per reach
      chains of five: 50/50 succeeded (100.0%) over 10 layouts, 250/250 visits
        control steps per chain mean 234.1, max 310; 37.6 ms wall per chain

The learned policy is faster (36 control steps per reach against 47), but a few of its
reaches never settle: it ends in a two-step chatter within 2 mm of the ball at about 12
cm/s, alternating its torques every control step. The stop monitor, which watches every
physics step, registers the visit all the same in these runs; the reach only costs the
world's full 240 control steps.

A larger run (``reach_trials(1000, seed=1, layouts=50)``, ``chain_trials(200, seed=1,
layouts=50)``): IK + PD found no failure (1000/1000 reaches, max 80 control steps;
200/200 chains, 1000/1000 visits); the learned policy 996/1000 reaches (99.6%; 35 ran to
the step limit) and 197/200 chains (98.5%, 995/1000 visits). Three of its four failed
reaches start with the elbow bent past 2.5 rad and end with it folded against its 3 rad
stop, 9 to 14 cm from the ball; the fourth is the chatter above without a registered
visit.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass
from pathlib import Path

from ltl2pddl.errors import InputError, expect_int
from skills.reacher.controllers import ReacherController, make_controller
from skills.reacher.env import CONTROL_DT
from skills.reacher.layout import COLOURS, Precedences
from skills.reacher.symbols import goto
from skills.reacher.world import ReacherWorld


@dataclass(frozen=True)
class ReachReport:
    """Outcome of ``trials`` attempts (single reaches, or chains of visits)."""

    what: str
    trials: int
    successes: int
    mean_steps: float
    max_steps: int
    wall_seconds: float
    """Mean wall time per trial."""
    layouts: int
    visits: int = 0
    visit_successes: int = 0
    unsettled: int = 0
    """Reaches (in chains: visits) that ran to the world's step limit without settling,
    whether or not they counted as visits."""

    @property
    def rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0


def _controller(controller: str | ReacherController, policy: Path | str | None
                ) -> ReacherController:
    """One controller for every world of a run (the learned one is loaded once)."""
    if isinstance(controller, str):
        return make_controller(controller, policy)
    if policy is not None:
        raise InputError("a policy file goes with a controller's name, not with a controller")
    return controller


def reach_trials(trials: int = 200, seed: int = 0, layouts: int = 10,
                 controller: str | ReacherController = "ik",
                 policy: Path | str | None = None) -> ReachReport:
    """Single reaches from random starts to random balls, without precedences.

    ``controller``: a name of ``CONTROLLERS`` (``policy``: the learned one's file, by
    default the shipped policy) or a controller."""
    trials = expect_int(trials, "reach_trials: trials", 1)
    layouts = expect_int(layouts, "reach_trials: layouts", 1)
    controller = _controller(controller, policy)
    rng = random.Random(f"reacher-reach-trials:{seed}")
    successes, steps, seconds, unsettled = 0, [], 0.0, 0
    for k in range(layouts):
        share = trials // layouts + (k < trials % layouts)
        if share == 0:
            continue
        with ReacherWorld(seed=k, precedences=Precedences.none(), controller=controller) as w:
            for _ in range(share):
                w.reset(rng.randrange(2**31))
                start = time.perf_counter()
                result = w.execute(goto(rng.choice(COLOURS)))
                seconds += time.perf_counter() - start
                successes += result.success
                steps.append(int(result.cost))
                unsettled += result.cost >= w.max_reach_steps
    return ReachReport("single reaches", trials, successes, sum(steps) / trials, max(steps),
                       seconds / trials, layouts, unsettled=unsettled)


def random_order(precedences: Precedences, rng: random.Random) -> tuple[str, ...]:
    """A uniformly drawn order of the five balls in which every visit counts."""
    done: list[str] = []
    while len(done) < len(COLOURS):
        ready = [b for b in COLOURS if b not in done and precedences.unlocked(b, done)]
        done.append(rng.choice(ready))
    return tuple(done)


def chain_trials(chains: int = 50, seed: int = 0, layouts: int = 10,
                 controller: str | ReacherController = "ik",
                 policy: Path | str | None = None) -> ReachReport:
    """Chains of five visits in random orders respecting the paper's precedences
    (``controller`` and ``policy`` as for ``reach_trials``)."""
    chains = expect_int(chains, "chain_trials: chains", 1)
    layouts = expect_int(layouts, "chain_trials: layouts", 1)
    controller = _controller(controller, policy)
    rng = random.Random(f"reacher-chain-trials:{seed}")
    successes = visits = unsettled = 0
    steps: list[int] = []
    seconds = 0.0
    for k in range(layouts):
        share = chains // layouts + (k < chains % layouts)
        if share == 0:
            continue
        with ReacherWorld(seed=k, controller=controller) as w:
            for _ in range(share):
                w.reset(rng.randrange(2**31))
                order = random_order(w.precedences, rng)
                start = time.perf_counter()
                results = [w.execute(goto(c)) for c in order]
                seconds += time.perf_counter() - start
                ok = sum(r.success for r in results)
                visits += ok
                successes += ok == len(order)
                steps.append(int(sum(r.cost for r in results)))
                unsettled += sum(r.cost >= w.max_reach_steps for r in results)
    return ReachReport("chains of five", chains, successes, sum(steps) / chains, max(steps),
                       seconds / chains, layouts, chains * len(COLOURS), visits, unsettled)


def describe(report: ReachReport) -> str:
    """Two lines: the success count, then the effort; a third if some reaches never
    settled (they ran to the world's step limit, and may still have counted as visits)."""
    text = (f"{report.what}: {report.successes}/{report.trials} succeeded "
            f"({100 * report.rate:.1f}%) over {report.layouts} layouts")
    if report.visits:
        text += (f", {report.visit_successes}/{report.visits} visits\n"
                 f"  control steps per chain mean {report.mean_steps:.1f}, max "
                 f"{report.max_steps}; {1000 * report.wall_seconds:.1f} ms wall per chain")
    else:
        text += (f"\n  control steps mean {report.mean_steps:.1f}, max {report.max_steps} "
                 f"({report.mean_steps * CONTROL_DT:.2f} s, {report.max_steps * CONTROL_DT:.2f} "
                 f"s simulated); {1000 * report.wall_seconds:.1f} ms wall per reach")
    if report.unsettled:
        text += (f"\n  {report.unsettled} {'visits' if report.visits else 'reaches'} ran to the "
                 "step limit without settling")
    return text


CONTROLLER_TITLES = {"learned": "learned (SAC+HER)", "ik": "IK + PD fallback"}
REACH_MARK = 0.97
CHAIN_MARK = 0.95
"""The issue's acceptance for the learned policy: single reaches and chains of five."""


@dataclass(frozen=True)
class SkillsBenchmark:
    """Both controllers on the same trials (``compare_controllers``)."""

    reports: tuple[tuple[str, ReachReport, ReachReport], ...]
    """(controller name, single reaches, chains of five), learned first."""

    @property
    def passed(self) -> bool:
        """The learned policy meets the marks (the fallback is shown beside it, not judged)."""
        return all(r.rate >= REACH_MARK and c.rate >= CHAIN_MARK
                   for name, r, c in self.reports if name == "learned")

    def format(self) -> str:
        lines = []
        for name, reaches, chains in self.reports:
            lines.append(f"{CONTROLLER_TITLES.get(name, name)}:")
            lines += ["  " + line for line in describe(reaches).splitlines()]
            lines += ["  " + line for line in describe(chains).splitlines()]
        return "\n".join(lines)


def compare_controllers(trials: int = 200, chains: int = 50, seed: int = 0, layouts: int = 10,
                        policy: Path | str | None = None,
                        controllers: tuple[str, ...] = ("learned", "ik")) -> SkillsBenchmark:
    """``trials`` single reaches and ``chains`` chains of five with each controller (the
    learned one from ``policy``, by default the shipped policy), on the same seeds: the
    same starts, balls and orders for both. ``ltl2pddl bench skills --domain reacher``."""
    reports = []
    for name in controllers:
        controller = make_controller(name, policy if name == "learned" else None)
        reports.append((name, reach_trials(trials, seed, layouts, controller),
                        chain_trials(chains, seed, layouts, controller)))
    return SkillsBenchmark(tuple(reports))


@dataclass(frozen=True)
class GainResult:
    kp: float
    kd: float
    settled: int
    pairs: int
    mean_steps: float
    """Over the pairs that settled."""


def gain_sweep(kps: tuple[float, ...] = (1.0, 4.0, 8.0),
               kds: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.4), pairs: int = 100,
               seed: int = 0, max_steps: int = 200) -> list[GainResult]:
    """The IK + PD controller's gains against control steps until settled (5 mm, 1 cm/s),
    over ``pairs`` random (start, goal) pairs of ``ReacherGoalEnv`` (the same for every
    gain): the sweep behind ``skills.reacher.controllers``' choice."""
    from skills.reacher.controllers import IKPDController
    from skills.reacher.env import ReacherGoalEnv, settled

    env = ReacherGoalEnv(max_steps=max_steps)
    results = []
    try:
        for kp in kps:
            for kd in kds:
                steps = []
                for i in range(pairs):
                    obs, _ = env.reset(seed=seed + i)
                    controller = IKPDController(kp, kd)
                    controller.begin(obs)
                    for t in range(1, max_steps + 1):
                        obs, *_ = env.step(controller.act(obs))
                        if settled(env.arm.state(), env.goal):
                            steps.append(t)
                            break
                mean = sum(steps) / len(steps) if steps else float("nan")
                results.append(GainResult(kp, kd, len(steps), pairs, mean))
    finally:
        env.close()
    return results


def main(argv: list[str] | None = None) -> None:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m skills.reacher.evaluation",
                                     description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--gains", action="store_true", help="sweep the PD gains instead")
    parser.add_argument("--policy", help="the learned controller's policy (.json); default: "
                        "the shipped one")
    args = parser.parse_args(argv)
    if args.gains:
        for r in gain_sweep():
            print(f"kp={r.kp:g} kd={r.kd:g}: {r.settled}/{r.pairs} settled, "
                  f"mean {r.mean_steps:.1f} control steps")
        return
    bench = compare_controllers(policy=args.policy)
    print(bench.format())
    if not bench.passed:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
