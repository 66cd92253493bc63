"""Outputs that cannot be written: what can be seen before the work is refused before it
(a dangling link, a folder that cannot be entered); what only shows at write time (a full
disk, a file size limit) is one named error and exit 1, the answer printed, and the
folder as it was. Output sets are written together: an interruption leaves none of them.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.app.commands import learn as learn_command
from ltl2pddl.app.commands.learn import LEARN_OUTPUTS
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.io.model_file import save_model

LEARN = ["learn", "--trajectories", "3", "--max-steps", "20", "--quiet"]
REPO = Path(__file__).resolve().parent.parent


def run_limited(args: list[str], file_kb: int, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The command line under a file size limit (``ulimit -f``): writes past it fail with
    EFBIG, as on a full disk."""
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_kb * 1024, file_kb * 1024))

    return subprocess.run([sys.executable, "-m", "ltl2pddl.app.cli", *args], cwd=cwd,
                          env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True,
                          text=True, timeout=600, preexec_fn=limit)


def no_outputs(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


@pytest.mark.parametrize("command", [
    LEARN,
    ["solve", "--model", "MODEL", "--formula", "F At(r3)", "--planner", "ltl2pddl-vi"],
])
def test_a_dangling_link_as_out_is_refused_before_the_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], room_model: LearnedModel,
        command: list[str]) -> None:
    save_model(room_model, tmp_path / "model.json")
    command = [str(tmp_path / "model.json") if a == "MODEL" else a for a in command]
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "gone" / "target")
    assert main([*command, "--out", str(link)]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip() == (f"ltl2pddl: error: --out {link} is a dangling symbolic "
                                    f"link (to {tmp_path / 'gone' / 'target'}); remove it, or "
                                    f"give another path")
    assert "learned" not in captured.out and "formula" not in captured.out


def test_an_out_under_a_folder_that_cannot_be_entered_is_refused_before_the_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """As root, a folder of mode 000 can still be entered; what a user without that right
    meets (``stat`` refused under it) is made so here for the folder itself."""
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0)
    if os.geteuid() == 0:
        stat = Path.stat

        def refused(self: Path, *args: object, **kwargs: object) -> os.stat_result:
            if locked in self.parents:
                raise PermissionError(13, "Permission denied", str(self))
            return stat(self, *args, **kwargs)  # type: ignore[arg-type]

        monkeypatch.setattr(Path, "stat", refused)
    try:
        assert main([*LEARN, "--out", str(locked / "inner" / "out")]) == 2
    finally:
        monkeypatch.undo()
        locked.chmod(0o700)
    err = capsys.readouterr().err
    assert err.strip() == (f"ltl2pddl: error: --out {locked / 'inner' / 'out'}: cannot look "
                           f"into {locked} (permission denied)")


def test_learn_on_a_full_disk_prints_the_rules_and_leaves_the_folder_as_it_was(
        tmp_path: Path) -> None:
    out = tmp_path / "learned"
    result = run_limited([*LEARN, "--out", str(out)], file_kb=40, cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert result.stderr.strip().splitlines()[-1] == (
        f"ltl2pddl: error: could not write the outputs into {out}: File too large; nothing "
        f"there was changed")
    assert "learned " in result.stdout and "FromTo(X,Y): pre At(X)" in result.stdout
    assert no_outputs(out) == []  # no file of the set, no staging folder


def test_solve_on_a_full_disk_prints_the_plan_and_writes_no_file(
        tmp_path: Path, room_model: LearnedModel) -> None:
    save_model(room_model, tmp_path / "model.json")
    out = tmp_path / "solved"
    result = run_limited(["solve", "--model", str(tmp_path / "model.json"), "--formula",
                          "F At(r3)", "--planner", "ltl2pddl-vi", "--out", str(out)],
                         file_kb=1, cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert "ltl2pddl-vi: plan of " in result.stdout and "(accepting)" in result.stdout
    assert result.stderr.strip().splitlines()[-1] == (
        f"ltl2pddl: error: could not write the outputs into {out}: File too large; nothing "
        f"there was changed")
    assert no_outputs(out) == []


def test_an_interrupted_learn_writes_none_of_its_five_files(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C after the first files were written once left some of the set: a folder
    that mixes a new dataset with an old model, say."""
    out = tmp_path / "learned"
    assert main([*LEARN, "--out", str(out)]) == 0
    before = {name: (out / name).read_bytes() for name in LEARN_OUTPUTS}

    def interrupted(model: LearnedModel, *args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(learn_command, "save_model", interrupted)  # after the dataset
    assert main([*LEARN, "--seed", "1", "--out", str(out), "--force"]) == 130
    assert {name: (out / name).read_bytes() for name in LEARN_OUTPUTS} == before
    assert no_outputs(out) == sorted(LEARN_OUTPUTS)
