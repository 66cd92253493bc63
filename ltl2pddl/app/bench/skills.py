"""``bench skills``: how often the skills succeed, per domain (``--domain``): the blocks'
Panda skills in PyBullet, learned policy against IK (``blocks_skills``); Room's learned FromTo
controller against shortest paths (``room_skills``); the Reacher's learned reaching policy
against IK (``reacher_skills``). One subcommand, since a user asks "how good are the skills"
and picks the world; the options a world does not take are refused by name."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.options import COUNT, TRUST_POLICY_HELP, WORKERS, backend_argument, quiet_argument
from ltl2pddl.errors import InputError


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench skills`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "skills", "skill success: blocks in PyBullet, learned "
                "policy vs IK (skills.md); --domain room, the learned FromTo "
                "controller vs shortest paths (room_skills.md); --domain reacher, "
                "the learned reaching policy vs IK (reacher_skills.md)",
                _main)
    p.add_argument("--domain", choices=("blocks", "room", "reacher"), default="blocks")
    p.add_argument("--trials", type=COUNT, default=None,
                   help="blocks: per operator and controller (default 100, quick 5); "
                   "room: passable trials per controller (default 1000, quick 100); "
                   "reacher: single reaches per controller (default 200, quick 20)")
    p.add_argument("--chains", type=COUNT, default=None,
                   help="reacher: chains of five visits per controller (default 50, "
                   "quick 5)")
    p.add_argument("--blocked", type=arguments.int_range(0, 100_000), default=None,
                   help="room: blocked trials per controller (default 1000, quick 100)")
    p.add_argument("--key-trials", type=arguments.int_range(0, 100_000), default=None,
                   help="room: passable trials from states with a key lying in the room "
                   "(default 200, quick 20)")
    p.add_argument("--layouts", type=arguments.int_range(0, 10_000), default=None,
                   help="room: random layouts to draw trials from (default 50, quick 5); "
                   "reacher: ball layouts (default 10, quick 2)")
    p.add_argument("--blocks", type=arguments.int_range(3, 6), default=None,
                   help="cubes, 3..6 (default 4)")
    p.add_argument("--policy", default=None,
                   help="the learned policy's .json (default: shipped)")
    p.add_argument("--workers", type=WORKERS, default=None,
                   help="trial jobs at a time (default 1): blocks, a controller and "
                   "operator each; room and reacher, a controller each")
    backend_argument(p)
    p.add_argument("--trust-policy", action="store_true", help=TRUST_POLICY_HELP)
    quiet_argument(p)


def _main(args: argparse.Namespace) -> int:
    if args.domain == "room":
        return _room(args)
    if args.domain == "reacher":
        return _reacher(args)
    return _blocks(args)


def _blocks(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import blocks_skills

    if any(v is not None for v in (args.blocked, args.key_trials, args.layouts)):
        raise InputError("--blocked, --key-trials and --layouts are for --domain room "
                         "(--layouts also for reacher)")
    if args.chains is not None:
        raise InputError("--chains is for --domain reacher")
    return blocks_skills.run(common.options(args, blocks_skills.SkillsOptions(),
                                            blocks_skills.QUICK))


def _room(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import room_skills

    if args.blocks is not None or args.chains is not None:
        raise InputError("--blocks is for --domain blocks, --chains for --domain reacher")
    return room_skills.run(common.options(args, room_skills.RoomSkillsOptions(),
                                          room_skills.QUICK))


def _reacher(args: argparse.Namespace) -> int:
    from ltl2pddl.app.bench import reacher_skills

    if any(v is not None for v in (args.blocks, args.blocked, args.key_trials)):
        raise InputError("--blocks is for --domain blocks; --blocked and --key-trials for "
                         "--domain room")
    return reacher_skills.run(common.options(args, reacher_skills.ReacherSkillsOptions(),
                                             reacher_skills.QUICK))
