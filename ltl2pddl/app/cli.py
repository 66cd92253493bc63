"""The ``ltl2pddl`` command line: the commands of ``ltl2pddl/app/commands/`` assembled, and
``main``, which turns a user's mistake into one line and an exit code.

Heavy packages (torch, the environments) are imported inside the commands that
need them, so ``ltl2pddl --help`` and ``import ltl2pddl`` stay fast.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from typing import NoReturn

from ltl2pddl.app.commands import (
    bench,
    compile,
    experiments,
    learn,
    map_plan,
    run,
    solve,
    train_skill,
)
from ltl2pddl.app.interrupts import interrupted, signals_as_exceptions
from ltl2pddl.app.options import policy_argument
from ltl2pddl.backends.base import JobsFailed
from ltl2pddl.errors import Ltl2pddlError
from ltl2pddl.io.files import OutputNotWritten


class _OneLineParser(argparse.ArgumentParser):
    """argparse's refusals in one line, like every other error of the command line: the
    usage block it prints by default buries the reason, and scripts read one line."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line (``command=None``), or what the ``command`` that will run needs
    (``""``: none, as for ``ltl2pddl --help``): the benchmarks' parsers (every module of
    ``app/bench/`` imported, a tenth of a second) are built for ``bench`` alone."""
    parser = _OneLineParser(
        prog="ltl2pddl",
        description="Learn a world's operators from random exploration, export them as PDDL, "
        "and plan for temporal-logic instructions.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for module in (learn, solve, compile, map_plan, run, train_skill, bench, experiments):
        if module is bench:
            bench.add_parser(sub, benchmarks=command in (None, "bench"))
        else:
            module.add_parser(sub)
    return parser


def _command(argv: list[str]) -> str:
    """The command word of ``argv``: its first word that is not an option (the root parser
    has no option that takes a value); ``""`` if there is none."""
    return next((word for word in argv if not word.startswith("-")), "")


def main(argv: list[str] | None = None) -> int:
    """Run one command. A user's mistake (any :class:`Ltl2pddlError`) prints one
    ``ltl2pddl: error: ...`` report and returns 2, like argparse's own errors; SIGINT and
    SIGTERM stop every planner process, print one line and return 130 / 143; jobs of a
    batch that failed (``JobsFailed``) print their names and reasons and return 3; anything
    else is a bug and keeps its traceback. The codes are those of docs/reliability.md."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(_command(argv)).parse_args(argv)
    # the commands say it in their own words (reports.rule_warnings), once
    warnings.filterwarnings("ignore", message="learn_model learned no rules",
                            category=UserWarning)
    with signals_as_exceptions() as received:
        try:
            if getattr(args, "policy", None) is not None:  # checked once, before any work
                args.policy = policy_argument(args)
            if getattr(args, "ray_connect_timeout", None) is not None:
                from ltl2pddl.backends.ray_backend import CONNECT_VARIABLE

                os.environ[CONNECT_VARIABLE] = repr(args.ray_connect_timeout)
            code = int(args.func(args))
        except JobsFailed as exc:  # not the user's input: jobs that ran and failed
            print(f"ltl2pddl: error: {exc}", file=sys.stderr)
            return 3
        except OutputNotWritten as exc:  # the work was done and its answer printed
            print(f"ltl2pddl: error: {exc}", file=sys.stderr)
            return 1
        except Ltl2pddlError as exc:
            print(f"ltl2pddl: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            return interrupted(received[0] if received else signal.SIGINT)
        if received:  # the signal's exception was swallowed on the way (see interrupts)
            return interrupted(received[0])
        return code


if __name__ == "__main__":
    sys.exit(main())
