"""``run --adapt``: the model's training data found, the relearner built, the adapted model saved.

Relearning needs the data the model was learned from (relearning from the executed
transitions alone would forget the rest), so ``run`` looks for ``dataset.jsonl`` beside the
model, where ``learn`` writes it (``--data FILE...`` names other trace files). Without
data, adaptation is off and ``run`` says so. The adapted model goes beside the old one,
``model.adapted.json`` for ``model.json``, with each revision and the transitions that
caused it in its metadata; the old model is never touched, and an adapted model of an
earlier run is replaced only with ``--force`` (checked before any work).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.revision import Revision
from ltl2pddl.core.symbols import Transition
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite
from ltl2pddl.io.model_file import save_model

if TYPE_CHECKING:
    from learners.repair import Relearner

DATA_NAME = "dataset.jsonl"
"""The training data's name beside the model (``learn``'s)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--adapt/--no-adapt`` and ``--data``, for ``run``."""
    parser.add_argument("--adapt", action=argparse.BooleanOptionalAction, default=True,
                        help="learn while acting: when the world contradicts the model, "
                        "relearn that operator from the training data and what was executed, "
                        "save MODEL.adapted.json beside the model and replan (default: on)")
    parser.add_argument("--data", nargs="+", default=None, metavar="FILE",
                        help="--adapt: the model's training data, trace files (default: "
                        f"{DATA_NAME} beside the model, where `learn` writes it)")


def adapted_path(model_path: Path) -> Path:
    """``model.adapted.json`` beside ``model.json``."""
    return model_path.with_name(f"{model_path.stem}.adapted{model_path.suffix or '.json'}")


def check_options(args: argparse.Namespace) -> None:
    """--data is refused where it would be ignored."""
    if not args.adapt and args.data is not None:
        raise InputError("--data is the training data adaptation relearns from; it does "
                         "nothing with --no-adapt")


def check_outputs(args: argparse.Namespace, model_path: Path) -> None:
    """Before any work: an adapted model of an earlier run is not replaced without --force,
    and the options are consistent (``check_options``)."""
    check_options(args)
    if not args.adapt:
        return
    target = adapted_path(model_path)
    if target.is_dir():
        raise InputError(f"{target} is a folder, where run saves the adapted model")
    if target.exists() and not args.force:
        raise RefusingToOverwrite(
            f"{target} exists from an earlier run; pass --force to replace it, --no-adapt "
            f"to keep it, or run with --model {target} to start from it")
    arguments.output_file(target, "--model (its adapted model)")
    for path in args.data or ():
        arguments.input_file(path, "--data")


def relearner(args: argparse.Namespace, model_path: Path, model: LearnedModel,
              seed: int | None = None) -> Relearner | None:
    """The relearner over the model's training data, or None (with a note on stderr) when
    adaptation is off or there are no data to relearn from."""
    if not args.adapt:
        return None
    from ltl2pddl.data.traces import read_traces

    paths = [Path(p) for p in args.data] if args.data else [model_path.parent / DATA_NAME]
    if not args.data and not paths[0].exists():
        print(f"note: adaptation is off: the model's training data is not at {paths[0]} "
              "(name it with --data FILE; --no-adapt silences this)", file=sys.stderr)
        return None
    datasets = read_traces(paths)
    _same_vocabulary(datasets, model, paths)
    from learners.repair import Relearner

    print(f"adaptation: on, relearning from {sum(len(d) for d in datasets)} transitions in "
          f"{', '.join(map(str, paths))} and what is executed")
    return Relearner(datasets, seed=seed)


def _same_vocabulary(datasets: list[Dataset], model: LearnedModel, paths: list[Path]) -> None:
    """``read_traces`` gave the files one vocabulary; it must be the model's."""
    sig, own = model.signature, datasets[0].universe.signature
    if (own.predicates, own.operators) != (sig.predicates, sig.operators):
        raise InputError(f"{', '.join(map(str, paths))}: the data's vocabulary differs from "
                         "the model's; pass the model's own training data with --data")


def save_adapted(model_path: Path, model: LearnedModel, revisions: tuple[Revision, ...],
                 force: bool) -> Path | None:
    """The run's final model beside the old one, with what changed it; None if nothing did."""
    if not revisions:
        return None
    target = adapted_path(model_path)
    metadata = dict(model.metadata)
    metadata["adaptation"] = {
        "from": str(model_path),
        "revisions": [_revision_json(r) for r in revisions],
    }
    adapted = LearnedModel(model.signature, model.rules, metadata)
    save_model(adapted, target, overwrite=force)
    return target


def _revision_json(revision: Revision) -> dict[str, Any]:
    return {
        "operator": revision.operator,
        "change": revision.describe(),
        "seconds": round(revision.seconds, 3),
        "transitions": revision.transitions,
        "unexplained": revision.unexplained,
        "evidence": [_transition_json(t) for t in revision.evidence],
    }


def _transition_json(t: Transition) -> dict[str, Any]:
    """A transition as the trace files spell it: atoms and the action as text."""
    return {"state": sorted(map(str, t.state)), "action": str(t.action),
            "next_state": sorted(map(str, t.next_state))}


def relearned_line(revision: Revision) -> str:
    """What ``run`` prints after a relearning."""
    check = (f"explains all {revision.transitions} transitions of {revision.operator}"
             if not revision.unexplained else "")
    how = "repaired the old rule" if revision.warm else "retrained the network"
    extra = f"; {check}" if check else ""
    return (f"  relearned {revision.describe()} ({revision.seconds:.2f} s, {how}{extra})")
