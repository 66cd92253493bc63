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

Measured on this machine (``nice -n 15 python -m skills.reacher.evaluation``, with a
benchmark running on the other core), IK + PD::

    single reaches: 200/200 succeeded (100.0%) over 10 layouts
      control steps mean 46.8, max 78 (0.78 s, 1.30 s simulated); 14.7 ms wall per reach
    chains of five: 50/50 succeeded (100.0%) over 10 layouts, 250/250 visits
      control steps per chain mean 234.1, max 310; 74.1 ms wall per chain

A larger run (``reach_trials(1000, seed=1, layouts=50)``, ``chain_trials(200, seed=1,
layouts=50)``) found no failure either: 1000/1000 reaches (max 80 control steps) and
200/200 chains (1000/1000 visits).
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass

from ltl2pddl.errors import expect_int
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

    @property
    def rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0


def reach_trials(trials: int = 200, seed: int = 0, layouts: int = 10,
                 controller: str = "ik") -> ReachReport:
    """Single reaches from random starts to random balls, without precedences."""
    trials = expect_int(trials, "reach_trials: trials", 1)
    layouts = expect_int(layouts, "reach_trials: layouts", 1)
    rng = random.Random(f"reacher-reach-trials:{seed}")
    successes, steps, seconds = 0, [], 0.0
    for k in range(layouts):
        share = trials // layouts + (k < trials % layouts)
        with ReacherWorld(seed=k, precedences=Precedences.none(), controller=controller) as w:
            for _ in range(share):
                w.reset(rng.randrange(2**31))
                start = time.perf_counter()
                result = w.execute(goto(rng.choice(COLOURS)))
                seconds += time.perf_counter() - start
                successes += result.success
                steps.append(int(result.cost))
    return ReachReport("single reaches", trials, successes, sum(steps) / trials, max(steps),
                       seconds / trials, layouts)


def random_order(precedences: Precedences, rng: random.Random) -> tuple[str, ...]:
    """A uniformly drawn order of the five balls in which every visit counts."""
    done: list[str] = []
    while len(done) < len(COLOURS):
        ready = [b for b in COLOURS if b not in done and precedences.unlocked(b, done)]
        done.append(rng.choice(ready))
    return tuple(done)


def chain_trials(chains: int = 50, seed: int = 0, layouts: int = 10,
                 controller: str = "ik") -> ReachReport:
    """Chains of five visits in random orders respecting the paper's precedences."""
    chains = expect_int(chains, "chain_trials: chains", 1)
    layouts = expect_int(layouts, "chain_trials: layouts", 1)
    rng = random.Random(f"reacher-chain-trials:{seed}")
    successes = visits = 0
    steps: list[int] = []
    seconds = 0.0
    for k in range(layouts):
        share = chains // layouts + (k < chains % layouts)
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
    return ReachReport("chains of five", chains, successes, sum(steps) / chains, max(steps),
                       seconds / chains, layouts, chains * len(COLOURS), visits)


def describe(report: ReachReport) -> str:
    """Two lines: the success count, then the effort."""
    text = (f"{report.what}: {report.successes}/{report.trials} succeeded "
            f"({100 * report.rate:.1f}%) over {report.layouts} layouts")
    if report.visits:
        return text + (f", {report.visit_successes}/{report.visits} visits\n"
                       f"  control steps per chain mean {report.mean_steps:.1f}, max "
                       f"{report.max_steps}; {1000 * report.wall_seconds:.1f} ms wall per chain")
    return text + (f"\n  control steps mean {report.mean_steps:.1f}, max {report.max_steps} "
                   f"({report.mean_steps * CONTROL_DT:.2f} s, {report.max_steps * CONTROL_DT:.2f} "
                   f"s simulated); {1000 * report.wall_seconds:.1f} ms wall per reach")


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
    args = parser.parse_args(argv)
    if args.gains:
        for r in gain_sweep():
            print(f"kp={r.kp:g} kd={r.kd:g}: {r.settled}/{r.pairs} settled, "
                  f"mean {r.mean_steps:.1f} control steps")
        return
    print(describe(reach_trials()))
    print(describe(chain_trials()))


if __name__ == "__main__":
    main()
