"""Options several commands share, defined once (planner limits, encoding, exploration,
workers and skills, backend, quiet), and ``--policy`` checked for the domain it drives."""

from __future__ import annotations

import argparse
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.errors import InputError

COUNT = arguments.int_range(1, 100_000)
"""Trajectories, steps, tasks, trials: at least one (0 used to mean the default, or an
empty result), at most 100000 (a typo of 10**9 would otherwise run for days)."""
WORKERS = arguments.int_range(1, 256)


TRUST_POLICY_HELP = ("load an SB3 .zip as --policy. Such zips keep their settings as Python "
                     "pickles, which can run any code when loaded: pass this only for a file "
                     "you trust. It is converted once to the safe .json + .pt format "
                     "(train-skill writes that format)")


def encoding_argument(parser: argparse.ArgumentParser) -> None:
    from ltl2pddl.ltl.conjunction import ENCODINGS

    parser.add_argument("--encoding", choices=ENCODINGS, default="auto",
                        help="how the instruction goes into the product: one minimal automaton "
                        "(single, Spot's), one per top-level conjunct run side by side "
                        "(parallel), or the formula's alternating automaton (linear: size "
                        "linear in the formula, no Spot; co-safe formulas by their syntax, or "
                        "LTLf; a formula of F, &, | and literals gets one witness action per "
                        "eventuality, no per-step bookkeeping); auto (default) takes linear "
                        "for such formulas from 5 atoms and for any formula of more than 10, "
                        "parallel for conjunctions (a problem's PDDL3 constraints too) once "
                        "one automaton could reach 32 states, single otherwise")


def quiet_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def engines_argument(parser: argparse.ArgumentParser, help: str | None = None) -> None:
    parser.add_argument("--engines", nargs="*", default=None, help=help)


def planner_limits(parser: argparse.ArgumentParser) -> None:
    """The planner comparisons' limits per call (``None``: the full or quick default)."""
    bench_timeout_argument(parser, "seconds per planner call")
    parser.add_argument("--memory-mb", type=arguments.int_range(64, 1 << 20), default=4096,
                        help="memory per planner call, 64..1048576 MB")


def exploration_arguments(parser: argparse.ArgumentParser, trajectories: str, max_steps: str,
                           local_probability: str | None = None) -> None:
    """How the random policy explores, for ``learn`` and for ``run``'s learning."""
    parser.add_argument("--trajectories", type=COUNT, default=None, help=trajectories)
    parser.add_argument("--max-steps", type=COUNT, default=100, help=max_steps)
    parser.add_argument("--local-probability", type=arguments.probability, default=0.5,
                        help=local_probability)


def collection_arguments(parser: argparse.ArgumentParser, workers: str) -> None:
    """The collection's processes and the skills driving a simulated world."""
    parser.add_argument("--workers", type=WORKERS, default=None, help=workers)
    controller_argument(parser)
    parser.add_argument("--policy", default=None,
                        help="the learned skills' policy: a .json description with its .pt "
                        "weights beside it (default: the one shipped in the package; "
                        "`ltl2pddl train-skill [--domain room]` makes another)")
    parser.add_argument("--trust-policy", action="store_true", help=TRUST_POLICY_HELP)


def controller_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", choices=("learned", "bfs", "ik"), default=None,
                        help="what executes the operators: learned (default; room: the DQN "
                        "controller, blocks-pybullet: the SAC+HER reaching policy), bfs "
                        "(room: shortest paths) or ik (blocks-pybullet: scripted IK)")


def backend_argument(parser: Any) -> None:
    from ltl2pddl.backends import BACKENDS

    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="where the jobs run: local processes (default), or Ray: the "
                        "cluster at RAY_ADDRESS, else a local Ray (pip install "
                        "'ltl2pddl[ray]')")
    parser.add_argument("--ray-connect-timeout", type=arguments.seconds_or_zero,
                        default=None, metavar="SECONDS",
                        help="with --backend ray and RAY_ADDRESS: how long to try the "
                        "cluster's address before giving up (default 30)")


def policy_argument(args: argparse.Namespace) -> str | None:
    """``--policy`` checked for the domain it drives (Room's DQN, the Reacher's or the
    Panda's SAC)."""
    domain = getattr(args, "domain", None)
    if domain in ("room", "reacher"):
        if args.trust_policy:
            raise InputError(f"--trust-policy converts SB3 zips of the Panda's reaching "
                             f"policy; {domain} policies are only read as .json + .pt")
        if domain == "reacher":
            from skills.reacher.policy_file import reacher_policy_argument

            return reacher_policy_argument(args.policy)
        from skills.room.policy_file import room_policy_argument

        return room_policy_argument(args.policy)
    from skills.blocks.reach import policy_argument

    return policy_argument(args.policy, args.trust_policy)


def bench_timeout_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--timeout`` of a planner benchmark (``None``: the full or quick default)."""
    parser.add_argument("--timeout", type=arguments.positive_seconds, default=None,
                        help=f"{what} (default {BENCH_TIMEOUT:g}, quick {QUICK_TIMEOUT:g})")


BENCH_TIMEOUT, QUICK_TIMEOUT = 60.0, 20.0
"""Seconds per planner call in the planner and route comparisons; a quick run is a
check that everything runs, not a measurement, so it gives up sooner."""


def add_pddl_input(parser: argparse.ArgumentParser, model_help: str) -> None:
    """``--pddl DOMAIN PROBLEM`` or ``--model MODEL``: one of the two is required."""
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--pddl", nargs=2, metavar=("DOMAIN", "PROBLEM"), default=None,
                        help="a PDDL domain and problem file (classical planning: any "
                        "conditions, conditional effects, action costs, PDDL3 constraints)")
    source.add_argument("--model", default=None, help=model_help)


def add_instruction_options(parser: argparse.ArgumentParser) -> None:
    """The options that say what the product compiles, shared by solve and compile."""
    parser.add_argument("--no-goal", action="store_true",
                        help="with --pddl: drop the problem's own :goal (by default a plan must "
                        "reach it and satisfy the formula)")


def seed_argument(parser: argparse.ArgumentParser, help: str | None = None) -> None:
    """``--seed``: an int from 0 to 2**32 - 1 (numpy's and the learner's range), default 0."""
    parser.add_argument("--seed", type=arguments.seed, default=0, help=help)


def semantics_and_encoding(parser: argparse.ArgumentParser, help: str | None = None) -> None:
    """``--semantics`` (how the formula reads a run: co-safe LTL, the default, or LTLf) and
    ``--encoding`` (how its automaton goes into the product), which go together wherever an
    instruction is compiled."""
    parser.add_argument("--semantics", choices=("cosafe", "ltlf"), default="cosafe", help=help)
    encoding_argument(parser)
