"""``ltl2pddl train-skill``: retrain a skill policy (the Panda's or the Reacher's reaching
policy, Room's DQN controller)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.options import quiet_argument, seed_argument
from ltl2pddl.errors import InputError

TRAIN_MIN_STEPS = 2_000
"""SAC starts learning after 1000 steps (``skills.blocks.reach``); fewer saved an
untrained policy."""


TRAIN_DEFAULTS = {"blocks": ("out/skills/reach_sac.json", 40_000, 20),
                  "room": ("out/skills/room_dqn.json", 600_000, 1000),
                  "reacher": ("out/skills/reacher_sac.json", 60_000, 200)}
"""Per ``train-skill --domain``: where the policy goes, training steps, evaluation trials."""
ROOM_TRAIN_MIN_STEPS = 10_000
"""DQN starts learning after 5000 steps (``skills.room.training``)."""


def _train_skill(args: argparse.Namespace) -> int:
    """Retrain the domain's skill policy and report how well it, and the skills built on
    it, do."""
    default_out, default_steps, default_trials = TRAIN_DEFAULTS[args.domain]
    out = arguments.output_file(args.out or default_out, "--out")
    args.steps = args.steps or default_steps
    args.skill_trials = default_trials if args.skill_trials is None else args.skill_trials
    if args.domain == "room" and args.steps < ROOM_TRAIN_MIN_STEPS:
        raise InputError(f"--steps {args.steps}: the Room DQN needs at least "
                         f"{ROOM_TRAIN_MIN_STEPS} (it starts learning after 5000)")
    if args.domain == "reacher" and args.skill_trials < 4:
        raise InputError(f"--skill-trials {args.skill_trials}: the Reacher's policy is always "
                         "measured (it takes seconds), on at least 4 reaches and 1 chain")
    from skills.common.policy_files import check_target

    check_target(out, args.force)  # before minutes of training, not after
    if args.domain == "room":
        return _train_room_skill(args, out)
    if args.domain == "reacher":
        return _train_reacher_skill(args, out)
    from skills.blocks.reach import THRESHOLD, train_reach_policy  # PyBullet: after the checks

    print(f"training SAC + HER to reach within {1000 * THRESHOLD:.0f} mm, {args.steps} steps "
          f"(seed {args.seed})")
    report = train_reach_policy(args.steps, seed=args.seed, path=out, progress=not args.quiet,
                                overwrite=args.force)
    print(f"trained in {report.seconds:.0f} s; reaches {100 * report.success_rate:.0f}% of 100 "
          f"held-out targets; saved to {report.path}")
    if args.skill_trials:
        from skills.blocks.evaluation import OPERATORS, skill_trials
        from skills.blocks.pybullet_world import BulletBlocksWorld

        world = BulletBlocksWorld(4, controller="learned", policy_path=out)
        for op in OPERATORS:
            r = skill_trials(world, op, args.skill_trials, seed=args.seed,
                             progress=not args.quiet)
            print(f"  {op:<11} {r.successes}/{r.trials} from random applicable states")
        world.close()
    print(f"use it with: ltl2pddl run --policy {out} ...")
    return 0


def _train_room_skill(args: argparse.Namespace, out: Path) -> int:
    """Train the Room controller's DQN, measure it on real layouts, then save it: exit 1
    (saved all the same, to be looked at) if it misses the acceptance figures."""

    from skills.room.evaluation import evaluate_controller
    from skills.room.learned import LearnedRoomController
    from skills.room.policy_file import save_room_policy
    from skills.room.training import NET_ARCH, train_room_controller

    print(f"training DQN ({'x'.join(map(str, NET_ARCH))} MLP) to leave a room towards a "
          f"neighbour, {args.steps} steps (seed {args.seed})")
    start = time.perf_counter()
    model = train_room_controller(args.steps, seed=args.seed, progress=not args.quiet)
    seconds = time.perf_counter() - start
    print(f"trained in {seconds:.0f} s")
    figures: dict[str, float | int | str] = {"steps": args.steps, "seed": args.seed,
                                             "training_seconds": round(seconds, 1)}
    report = None
    if args.skill_trials:
        report = evaluate_controller(LearnedRoomController(model), args.skill_trials,
                                     args.skill_trials, seed=args.seed,
                                     progress=not args.quiet)
        print(f"on {args.skill_trials} passable and {args.skill_trials} blocked trials in "
              "random layouts:\n  " + report.summary().replace("\n", "\n  "))
        figures.update(success_rate=round(report.success_rate, 4),
                       step_ratio=round(report.step_ratio, 4),
                       false_successes=report.false_successes)
    path = save_room_policy(model, out, overwrite=args.force, **figures)
    print(f"saved to {path}; use it with: ltl2pddl run --domain room --policy {path} ...")
    if report is not None and not report.acceptable():
        print("below the acceptance figures (99% success, step ratio 1.1, no false success): "
              "train longer (--steps) or with another --seed", file=sys.stderr)
        return 1
    return 0


def _train_reacher_skill(args: argparse.Namespace, out: Path) -> int:
    """Train the Reacher's reaching policy, measure single reaches and chains of five as
    ``bench skills --domain reacher`` does, then save it with the figures: exit 1 (saved
    all the same, to be looked at) if it misses the marks."""
    from skills.reacher.evaluation import CHAIN_MARK, REACH_MARK, describe
    from skills.reacher.training import NET_ARCH, retrain_reacher_policy

    reaches, chains = args.skill_trials, args.skill_trials // 4
    print(f"training SAC + HER ({'x'.join(map(str, NET_ARCH))} MLP) to stop the fingertip at "
          f"a ball, {args.steps} steps (seed {args.seed}); then {reaches} reaches and "
          f"{chains} chains of five")
    report = retrain_reacher_policy(out, args.steps, seed=args.seed, overwrite=args.force,
                                    progress=not args.quiet, reach_count=reaches,
                                    chain_count=chains)
    print(f"trained in {report.seconds:.0f} s")
    for figures in (report.reaches, report.chains):
        print("  " + describe(figures).replace("\n", "\n  "))
    print(f"saved to {report.path}; use it with: ltl2pddl run --domain reacher --policy "
          f"{report.path} ...")
    if not report.passed:
        print(f"below the marks ({100 * REACH_MARK:.0f}% of reaches, {100 * CHAIN_MARK:.0f}% "
              "of chains): train longer (--steps) or with another --seed", file=sys.stderr)
        return 1
    return 0


def add_parser(sub: Any) -> None:
    train = sub.add_parser("train-skill", help="retrain a skill policy: the Panda's reaching "
                           "policy (SAC + HER) that the blocks skills are composed from; with "
                           "--domain room the DQN controller executing FromTo; with --domain "
                           "reacher the 2-link arm's reaching policy (SAC + HER)")
    train.add_argument("--domain", choices=tuple(TRAIN_DEFAULTS), default="blocks")
    train.add_argument("--steps", type=arguments.int_range(TRAIN_MIN_STEPS, 100_000_000),
                       default=None,
                       help="environment steps (blocks: default 40000, about 98%% of targets "
                       "at 5 mm; room: default 600000; reacher: default 60000, about 17 CPU "
                       "minutes)")
    seed_argument(train)
    train.add_argument("--out", default=None,
                       help="where to save the policy's description, its weights going beside "
                       "it as .pt (default: out/skills/reach_sac.json, room_dqn.json or "
                       "reacher_sac.json; the package's own are in skills/<domain>/data)")
    train.add_argument("--skill-trials", type=arguments.int_range(0, 100_000), default=None,
                       help="then measure it (0: skip): blocks, each skill this many times "
                       "(default 20); room, this many passable and as many blocked moves in "
                       "random layouts (default 1000); reacher, this many single reaches and "
                       "a quarter as many chains of five (default 200, at least 4)")
    train.add_argument("--force", action="store_true", help="replace an existing file")
    quiet_argument(train)
    train.set_defaults(func=_train_skill)
