"""`ltl2pddl run`, `learn` in PyBullet and `train-skill`: what a user types, end to end."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.io.model_file import load_model, save_model
from skills.blocks.symbolic_world import disagreements

pytestmark = [pytest.mark.pybullet, pytest.mark.engines]

TASK = "F(On(red,blue) & F On(green,red))"


@pytest.fixture(scope="module")
def model_file(tmp_path_factory: pytest.TempPathFactory, blocks_model: LearnedModel) -> Path:
    path = tmp_path_factory.mktemp("model") / "model.json"
    save_model(blocks_model, path)
    return path


def test_run_executes_the_instruction_with_the_skills_and_films_it(
    model_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    gif, frames = tmp_path / "run.gif", tmp_path / "frames"
    args = ["run", "--domain", "blocks", "--formula", TASK, "--model", str(model_file),
            "--gif", str(gif), "--frames", str(frames)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "instruction satisfied on the world's labels" in out
    assert "edge costs: the reaching policy's critic" in out
    assert "Place(green,red)" in out and "accepting" in out
    with Image.open(gif) as image:
        assert image.n_frames > 20 and image.size == (320, 240)
    pngs = sorted(frames.glob("frame_*.png"))
    assert len(pngs) > 20
    # nothing is overwritten without --force, and the refusal comes before any work
    assert main(args) == 2
    assert "run.gif already exists; pass --force" in capsys.readouterr().err


def test_run_names_what_is_wrong(model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["run", "--domain", "blocks", "--model", str(model_file)]
    assert main(base + ["--formula", "F On(red,purple)"]) == 2
    assert "purple" in capsys.readouterr().err
    assert main(base + ["--formula", TASK, "--planner", "pyperplan", "--costs", "critic"]) == 2
    assert "pyperplan cannot minimise action costs" in capsys.readouterr().err
    assert main(base + ["--formula", TASK, "--planner", "lama9000"]) == 2
    assert "lama9000" in capsys.readouterr().err


def test_learn_in_pybullet_with_parallel_workers(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Two spawned worker processes, each with its own simulator; short trajectories
    already show all four rules, and they are the true semantics."""
    out = tmp_path / "learned"
    code = main(["learn", "--domain", "blocks-pybullet", "--trajectories", "4", "--max-steps",
                 "25", "--workers", "2", "--out", str(out), "--quiet"])
    assert code == 0
    assert "2 worker processes" in capsys.readouterr().out
    model = load_model(out / "model.json")
    checked, wrong = disagreements(model, 4)
    assert checked == 3000 and not wrong, wrong[:3]


def test_train_skill_refuses_to_replace_a_policy_before_training(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    existing = tmp_path / "mine.json"
    existing.write_bytes(b"a user's policy")
    assert main(["train-skill", "--out", str(existing), "--steps", "2000"]) == 2
    assert "mine.json already exist(s); pass --force" in capsys.readouterr().err
    assert existing.read_bytes() == b"a user's policy"


def test_run_replans_when_someone_else_moves_a_cube(
    model_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """With --disturb the world changes behind the model's back; the run notices on the
    labels, says what differs, replans from there and still satisfies the instruction."""
    args = ["run", "--domain", "blocks", "--formula", TASK, "--model", str(model_file),
            "--controller", "ik", "--disturb", "0.5", "--seed", "0"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "UNEXPECTED OUTCOME" in out and "the model expected otherwise: +" in out
    assert "replan 1:" in out
    assert "instruction satisfied on the world's labels" in out
    assert main(["run", "--domain", "room", "--formula", "F Visited(r3)", "--model",
                 str(model_file), "--disturb", "0.5"]) == 2
    assert "--disturb applies to simulated worlds" in capsys.readouterr().err
