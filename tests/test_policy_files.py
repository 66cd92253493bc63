"""Policy files: nothing is unpickled unless trusted, and every fault names file and field.

Bad inputs to ``--policy`` (a crafted SB3 zip, corrupt or mismatched descriptions and
weights) and to ``train-skill --out``, through the Python API and the command line.
"""

from __future__ import annotations

import base64
import hashlib
import json
import pickle
import re
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from ltl2pddl.app.cli import main
from ltl2pddl.errors import InputError, Ltl2pddlError
from ltl2pddl.io.files import FileFormatError, NoSuchFile, RefusingToOverwrite
from skills.blocks.controllers import PolicyController
from skills.blocks.policy_files import build, load_policy, read_description, save_policy
from skills.blocks.reach import DEFAULT_POLICY, load_reach_policy, policy_argument

STARTS = np.array([[0.511, 0.27, 0.315], [0.363, -0.136, 0.352], [0.282, 0.218, 0.323],
                   [0.453, -0.134, 0.126]], dtype=np.float32)
GOALS = np.array([[0.374, -0.037, 0.212], [0.485, 0.337, 0.321], [0.51, 0.332, 0.102],
                  [0.339, 0.077, 0.037]], dtype=np.float32)
ZIP_ACTIONS = [[-0.7647349238395691, -0.8710296154022217, -0.32856428623199463],
               [0.28119611740112305, 0.8225357532501221, 0.3924896717071533],
               [0.7557022571563721, 0.4921879768371582, -0.9401189684867859],
               [-0.8649601340293884, 0.9126334190368652, -0.8038607239723206]]
ZIP_COSTS = [17.911968231201172, 19.774551391601562, 18.144275665283203, 15.630611419677734]
"""What the SB3 zip this package used to ship (``reach_sac.zip``, loaded by SB3's own
loader) answered for ``STARTS``/``GOALS``: the converted files must answer the same."""


def _actions(controller: PolicyController) -> np.ndarray:
    return np.stack([controller.policy.predict(
        {"observation": s, "achieved_goal": s, "desired_goal": g}, deterministic=True)[0]
        for s, g in zip(STARTS, GOALS, strict=True)])


def _small_reach_model() -> Any:
    """A freshly initialised, small SAC with the reaching env's spaces."""
    torch.manual_seed(0)
    description = read_description(DEFAULT_POLICY)
    description["net_arch"] = [16, 8]
    return build(description)


def _crafted_zip(path: Path, marker: Path) -> Path:
    """An SB3-shaped zip whose ``data`` carries a pickle that creates ``marker`` when
    unpickled, as SB3's loader does with every ``:serialized:`` entry."""

    class Payload:
        def __reduce__(self) -> tuple[Callable[..., Any], tuple[str, str]]:
            return (open, (str(marker), "w"))

    blob = base64.b64encode(pickle.dumps(Payload())).decode()
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps({"policy_class": {":type:": "x", ":serialized:": blob}}))
        z.writestr("_stable_baselines3_version", "2.9.2")
    return path


# ---- code in a zip does not run ---------------------------------------------------------

def test_crafted_zip_is_refused_and_runs_nothing(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    marker = tmp_path / "pwned"
    crafted = _crafted_zip(tmp_path / "policy.zip", marker)
    with pytest.raises(InputError, match="pickles, which can run code.*--trust-policy"):
        load_reach_policy(crafted)
    with pytest.raises(InputError, match="--trust-policy"):
        PolicyController.load(crafted)
    for command in (["run", "--domain", "blocks", "--formula", "F On(red,blue)"],
                    ["learn", "--domain", "blocks-pybullet", "--out", str(tmp_path / "o")],
                    ["bench", "skills", "--quick", "--out", str(tmp_path / "b")]):
        assert main([*command, "--policy", str(crafted)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("ltl2pddl: error: --policy") and "--trust-policy" in err
        assert len(err.strip().splitlines()) == 1
    assert not marker.exists()
    assert not (tmp_path / "o").exists() and not (tmp_path / "b").exists()


def test_the_crafted_zip_really_would_run_code(tmp_path: Path) -> None:
    """The refusal above is what protects: SB3's loader does run the crafted pickle."""
    marker = tmp_path / "pwned"
    crafted = _crafted_zip(tmp_path / "policy.zip", marker)
    with pytest.raises(Exception):  # noqa: B017 - SB3 fails after unpickling, any way it likes
        load_reach_policy(crafted, trust=True)
    assert marker.exists()


def test_trusted_zip_is_converted_once_and_acts_the_same(tmp_path: Path) -> None:
    model = _small_reach_model()
    source = tmp_path / "theirs.zip"
    model.save(source)
    converted = policy_argument(str(source), trust=True)
    assert converted is not None and converted.endswith(".json")
    assert not converted.startswith(str(tmp_path))  # a private copy; the user's folder untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["theirs.zip"]
    assert np.array_equal(_actions(PolicyController(load_reach_policy(converted))),
                          _actions(PolicyController(load_reach_policy(source, trust=True))))


# ---- the shipped policy --------------------------------------------------------------------

def test_shipped_policy_is_safe_small_and_answers_as_the_zip_did() -> None:
    assert DEFAULT_POLICY.suffix == ".json"
    assert not list(DEFAULT_POLICY.parent.glob("*.zip"))
    weights = DEFAULT_POLICY.with_suffix(".pt")
    assert weights.stat().st_size < 1_500_000
    tensors = torch.load(weights, map_location="cpu", weights_only=True)
    assert tensors and all(isinstance(t, torch.Tensor) for t in tensors.values())
    controller = PolicyController.load()
    assert float(controller.policy.gamma) == 0.95
    # float32 arithmetic: a few ulps apart on another BLAS path (costs are about 20)
    np.testing.assert_allclose(_actions(controller), ZIP_ACTIONS, atol=1e-6)
    np.testing.assert_allclose(controller.cost_to_go(STARTS, GOALS), ZIP_COSTS, rtol=1e-6,
                               atol=1e-5)
    _, skill = load_policy(DEFAULT_POLICY)
    assert skill["threshold"] == 0.005


# ---- round trip and writing -------------------------------------------------------------

def test_round_trip_of_a_fresh_policy_gives_identical_actions_and_values(tmp_path: Path) -> None:
    model = _small_reach_model()
    path = save_policy(model, tmp_path / "p.json", threshold=0.01)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json", "p.pt"]
    loaded, skill = load_policy(path)
    assert skill == {"threshold": 0.01}
    before, after = PolicyController(model), PolicyController(loaded)
    assert np.array_equal(_actions(before), _actions(after))
    assert np.array_equal(before.cost_to_go(STARTS, GOALS), after.cost_to_go(STARTS, GOALS))


def test_save_never_overwrites_without_permission(tmp_path: Path) -> None:
    model = _small_reach_model()
    (tmp_path / "p.pt").write_bytes(b"a user's weights")
    with pytest.raises(RefusingToOverwrite, match="p.pt"):
        save_policy(model, tmp_path / "p.json")
    assert (tmp_path / "p.pt").read_bytes() == b"a user's weights"
    save_policy(model, tmp_path / "p.json", overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json", "p.pt"]  # no partials
    with pytest.raises(InputError, match=r"\.json description"):
        save_policy(model, tmp_path / "p.zip")


@pytest.mark.parametrize("name, existing, message", [
    ("p.zip", None, r"\.json description"),
    ("p.json", "p.pt", "p.pt already exist"),
    ("p.json", "p.json", "already exist"),
])
def test_train_skill_refuses_a_bad_out_before_training(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, existing: str | None,
        message: str) -> None:
    if existing:
        (tmp_path / existing).write_text("mine")
    assert main(["train-skill", "--out", str(tmp_path / name), "--steps", "2000",
                 "--skill-trials", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ltl2pddl: error:") and re.search(message, err)
    if existing:
        assert (tmp_path / existing).read_text() == "mine"


# ---- corrupt and mismatched files ------------------------------------------------------

@pytest.fixture()
def saved(tmp_path: Path) -> Path:
    return save_policy(_small_reach_model(), tmp_path / "p.json")


def _edit(path: Path, change: Callable[[dict[str, Any]], None]) -> None:
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def _set(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    return lambda d: d.__setitem__(key, value)


@pytest.mark.parametrize("change, field", [
    (_set("format", "sb3"), "format: expected 'ltl2pddl-sb3-policy'"),
    (_set("version", 2), "version: expected 1"),
    (_set("gamma", "0.95"), "gamma: expected a finite number"),
    (_set("gamma", 1.0), r"gamma: expected a number in \(0, 1\)"),
    (_set("net_arch", [16, -8]), r"net_arch\[1\]: expected a positive integer"),
    (_set("net_arch", {"pi": [16]}), "net_arch: expected a list of layer sizes or"),
    (_set("activation", "os.system"), "activation: expected 'ReLU'"),
    (_set("n_critics", True), "n_critics: expected a positive integer"),
    (_set("n_critics", 1000), "n_critics: expected at most 16 critics, got 1000"),
    (_set("net_arch", [1_000_000_000]),
     r"net_arch\[0\]: expected a layer of at most 16384 units, got 1000000000"),
    (_set("net_arch", {"pi": [16], "qf": [8] * 40}), "net_arch.qf: expected at most 32 layers"),
    (_set("net_arch", [16384] * 32),
     r"net_arch: expected a network of at most 50,000,000 weights; .* has at least 8,3"),
    (_set("share_features_extractor", "no"), "share_features_extractor: expected a boolean"),
    (_set("weights", "../other.pt"), "weights: expected a file name beside"),
    (lambda d: d.pop("n_critics"), "n_critics: missing"),
    (lambda d: d["observation_space"]["spaces"][1]["low"].__setitem__(1, "x"),
     r"observation_space.spaces\[1\].low\[1\]: expected a finite number"),
    (lambda d: d["observation_space"]["spaces"][2].__setitem__("name", "achieved_goal"),
     r"observation_space.spaces\[2\].name: expected a name not used before"),
    (lambda d: d["action_space"].__setitem__("high", [1.0, 1.0]),
     "action_space.high: expected as many bounds as low"),
    (lambda d: d["action_space"].__setitem__("dtype", "object"),
     "action_space.dtype: expected 'float32' or 'float64'"),
])
def test_a_bad_description_names_file_and_field(saved: Path, change: Callable[..., None],
                                                field: str) -> None:
    _edit(saved, change)
    with pytest.raises(FileFormatError, match=f"^{saved}: {field}"):
        load_reach_policy(saved)


def test_a_policy_of_another_task_is_refused(tmp_path: Path) -> None:
    from gymnasium import spaces

    description = read_description(DEFAULT_POLICY)
    description.update(net_arch=[8], action_space=spaces.Box(-1.0, 1.0, shape=(2,)))
    other = save_policy(build(description), tmp_path / "other.json")
    load_policy(other)  # a sound file...
    with pytest.raises(FileFormatError, match=r"other.json: action_space: expected a 3-d Box"):
        load_reach_policy(other)  # ...but not a reaching policy


def test_not_json_at_all(saved: Path, capsys: pytest.CaptureFixture[str]) -> None:
    saved.write_text("{" * 100_000)
    with pytest.raises(FileFormatError, match="not a JSON policy description"):
        load_reach_policy(saved)
    saved.write_bytes(b"\xff\xfe")
    assert main(["run", "--domain", "blocks", "--formula", "F On(red,blue)",
                 "--policy", str(saved)]) == 2
    assert str(saved) in capsys.readouterr().err


def _replace_weights(saved: Path, write: Callable[[Path], None]) -> Path:
    """New weights under the description, with the description's SHA-256 updated to match,
    so that what is tested is the weights' content, not the checksum."""
    weights = saved.with_suffix(".pt")
    write(weights)
    _edit(saved, _set("weights_sha256", hashlib.sha256(weights.read_bytes()).hexdigest()))
    return weights


def test_weights_of_another_save_are_refused(saved: Path) -> None:
    other = save_policy(_small_reach_model(), saved.with_name("q.json"))
    weights = saved.with_suffix(".pt")
    torch.manual_seed(1)
    save_policy(build(read_description(other)), other, overwrite=True)
    weights.write_bytes(other.with_suffix(".pt").read_bytes())
    with pytest.raises(FileFormatError, match="weights_sha256 differs"):
        load_reach_policy(saved)
    with pytest.raises(FileFormatError, match="weights_sha256 differs"):
        policy_argument(str(saved))  # the command line's early check sees it too


def test_missing_weights(saved: Path) -> None:
    saved.with_suffix(".pt").unlink()
    with pytest.raises(NoSuchFile, match=r"p\.pt: no such file \(the weights named by"):
        load_reach_policy(saved)


def test_weights_that_are_no_state_dict_or_hold_objects_are_refused(saved: Path,
                                                                   tmp_path: Path) -> None:
    _replace_weights(saved, lambda w: w.write_bytes(b"not torch" * 1000))
    with pytest.raises(FileFormatError, match=r"p\.pt: not a plain torch state dict"):
        load_reach_policy(saved)
    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self) -> tuple[Callable[..., Any], tuple[str, str]]:
            return (open, (str(marker), "w"))

    _replace_weights(saved, lambda w: torch.save({"actor.mu.bias": Payload(),
                                                  "padding": torch.zeros(2000)}, w))
    with pytest.raises(FileFormatError, match="not a plain torch state dict"):
        load_reach_policy(saved)
    with pytest.raises(FileFormatError, match="not a plain torch state dict"):
        policy_argument(str(saved))  # at the door, not when a worker loads it
    assert not marker.exists()


def test_a_network_the_weights_cannot_hold_is_refused_before_it_is_built(
        saved: Path) -> None:
    """Within the bounds, but far larger than the weights: refused from the file's size,
    at the door, before torch allocates anything."""
    _edit(saved, _set("net_arch", {"pi": [4096, 4096], "qf": [8]}))
    for check in (load_reach_policy, lambda path: policy_argument(str(path))):
        with pytest.raises(FileFormatError, match=r"p\.json: net_arch .* describes a network "
                           r"of at least 16,8\d\d,\d\d\d weights .* and p\.pt holds"):
            check(saved)


def test_weights_of_the_wrong_shape_name_the_tensor(saved: Path) -> None:
    def write(w: Path) -> None:
        tensors = torch.load(saved.with_suffix(".pt"), weights_only=True)
        tensors["actor.mu.bias"] = torch.zeros(5)
        torch.save(tensors, w)

    _replace_weights(saved, write)
    with pytest.raises(FileFormatError, match=r"tensor actor\.mu\.bias: expected shape \(3,\)"):
        load_reach_policy(saved)


@pytest.mark.parametrize("given, message", [
    ("nowhere.json", "no such policy file"),
    (".", "is a folder"),
    ("p.txt", r"expected a policy description \(\.json\)"),
])
def test_command_line_policy_paths(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   given: str, message: str) -> None:
    (tmp_path / "p.txt").write_text("{}")
    path = tmp_path / given
    with pytest.raises(Ltl2pddlError, match=message):
        policy_argument(str(path))
    assert main(["run", "--domain", "blocks", "--formula", "F On(red,blue)",
                 "--policy", str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_weights_path_or_stem_finds_the_description(saved: Path) -> None:
    assert policy_argument(str(saved.with_suffix(".pt"))) == str(saved)
    assert policy_argument(str(saved.with_suffix(""))) == str(saved)
    assert policy_argument(None) is None
