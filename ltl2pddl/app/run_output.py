"""What ``run`` prints while it follows an instruction, and how it ends: one place for the
domains' worlds and for ``run --pddl``, so both read alike."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import adaptation
from ltl2pddl.app.reports import state_name
from ltl2pddl.core.revision import Revision
from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.engines.status import PlanStatus

if TYPE_CHECKING:
    from ltl2pddl.execution.follow import FollowResult, Observer, Step
    from skills.recording import FrameRecorder


def observer(planner: str, automaton: Any, recorder: FrameRecorder | None = None) -> Observer:
    """Progress lines for every (re)plan, operator and relearning, and the film's captions."""
    from ltl2pddl.execution.follow import Observer

    def planned(plan: tuple[GroundAction, ...], seconds: float, replan: int) -> None:
        what = "plan" if replan == 0 else f"replan {replan}"
        print(f"{what}: {len(plan)} operators from {planner} in {seconds:.1f} s: "
              + ", ".join(map(str, plan)))

    def executed(step: Step) -> None:
        accept = "  accepting" if step.automaton_state in automaton.accepting else ""
        print(f"  {str(step.action):<22} {_verdict(step):<28} automaton "
              f"{state_name(automaton, step.automaton_state)}"
              f"{accept}  ({step.seconds:.2f} s)", flush=True)
        if step.surprise and step.success:
            gained = sorted(map(str, step.observed - step.expected))
            lost = sorted(map(str, step.expected - step.observed))
            print("      the model expected otherwise: "
                  + ", ".join([f"+{a}" for a in gained] + [f"-{a}" for a in lost]))
        if recorder is not None:
            recorder.caption = (f"after {step.action}: automaton "
                                f"{state_name(automaton, step.automaton_state)}{accept}")

    def starting(action: GroundAction, q: int) -> None:
        if recorder is not None:
            recorder.caption = f"{action}   (automaton {state_name(automaton, q)})"

    def relearned(revision: Revision) -> None:
        print(adaptation.relearned_line(revision), flush=True)

    return Observer(planned=planned, starting=starting, executed=executed, relearned=relearned)


def _verdict(step: Step) -> str:
    """How an operator went: a failure the world reports as its skill's (restored) is told
    apart from one the world refused, which is what adaptation learns from."""
    if not step.surprise:
        return "ok"
    if not step.success:
        return "SKILL FAILED, world restored" if step.disturbed else "FAILED: the world refused"
    return "UNEXPECTED OUTCOME" + (" (disturbed)" if step.disturbed else "")


def finish(result: FollowResult, model_path: Path, force: bool) -> int:
    """The verdict line, the adapted model saved if the run changed it; the exit code: 0
    satisfied, 1 not, 3 when a planner failed (not the world's answer)."""
    verdict = "satisfied" if result.accepted else f"NOT satisfied: {result.failure}"
    count = len(result.revisions)
    relearned = (f", {count} relearning{'' if count == 1 else 's'} "
                 f"({sum(r.seconds for r in result.revisions):.2f} s)"
                 if result.revisions else "")
    replans = f"{result.replans} replan{'' if result.replans == 1 else 's'}"
    print(f"instruction {verdict} on the world's labels after {result.operators} "
          f"operators, {replans}{relearned}, {result.seconds:.1f} s "
          f"({result.planning_seconds:.1f} s planning)")
    if result.model is not None:
        saved = adaptation.save_adapted(model_path, result.model, result.revisions, force)
        if saved is not None:
            print(f"adapted model saved to {saved} (the rules it changed and the transitions "
                  f"that changed them are in its metadata; {model_path} is unchanged)")
    if result.accepted:
        return 0
    return 3 if result.planner_status not in (None, PlanStatus.UNSOLVABLE) else 1
