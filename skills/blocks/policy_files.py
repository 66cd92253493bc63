"""Policy files that load without unpickling: a JSON description plus torch weights.

An SB3 ``.zip`` keeps its settings as pickles, so loading one from elsewhere can run any
code its author wrote. A policy here is instead two files side by side:

- ``NAME.json``: what is needed to rebuild the network (algorithm and policy class, the
  observation and action spaces, ``net_arch``, activation, number of critics, gamma) and
  the skill's own settings (its success threshold), plus the weights' SHA-256;
- ``NAME.pt``: the actor's and critic's tensors as a plain state dict, read with
  ``torch.load(..., weights_only=True)``, which builds tensors and nothing else.

The loader rebuilds the SB3 SAC model from the description (with an env that only
carries the spaces, so no simulator is opened) and loads the tensors into it. Only what
acting and the critic's costs need is restored: the target critic is a copy of the
critic, and optimizers and the replay buffer are not kept.

A file from elsewhere that is an SB3 zip is refused unless the caller trusts it
(``trust=True``, ``--trust-policy``); ``convert_sb3_zip`` turns a trusted zip into this
format once.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import zipfile
from collections import OrderedDict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError, NoSuchFile, RefusingToOverwrite, UnreadableFile

if TYPE_CHECKING:
    from stable_baselines3 import SAC

FORMAT = "ltl2pddl-sb3-policy"
VERSION = 1
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU")
"""``torch.nn`` activations a description may name (a name, never an importable path)."""

UNTRUSTED_ZIP = ("its settings are Python pickles, which can run code when loaded; pass "
                 "--trust-policy (trust=True in Python) if you trust where it came from")


class _SpacesOnly(gym.Env[Any, Any]):
    """An env that only has spaces: SB3 builds a model from an env, and acting needs
    nothing else (a real env would open a simulator)."""

    def __init__(self, observation_space: spaces.Space[Any], action_space: spaces.Space[Any]
                 ) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def step(self, action: Any) -> Any:
        raise NotImplementedError("a rebuilt policy has no environment to step")

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        raise NotImplementedError("a rebuilt policy has no environment to reset")


# ---- writing ---------------------------------------------------------------------------

def _box_json(box: spaces.Space[Any], where: str) -> dict[str, Any]:
    if not isinstance(box, spaces.Box) or len(box.shape) != 1:
        raise InputError(f"{where}: only one-dimensional Box spaces can be saved, got {box}")
    return {"type": "Box", "low": [float(x) for x in box.low],
            "high": [float(x) for x in box.high], "dtype": str(box.dtype)}


def _space_json(space: spaces.Space[Any], where: str) -> dict[str, Any]:
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": [{"name": name, **_box_json(sub, f"{where}.{name}")}
                                           for name, sub in space.spaces.items()]}
    return _box_json(space, where)


def describe(model: SAC, weights_name: str, **skill: Any) -> dict[str, Any]:
    """The JSON description of ``model`` (``skill``: settings of the skill it drives)."""
    kwargs = dict(model.policy_kwargs)
    if kwargs.get("use_sde"):
        raise InputError("policies with state-dependent exploration (use_sde) are not supported")
    activation = kwargs.get("activation_fn")
    activation_name = "ReLU" if activation is None else activation.__name__
    if activation_name not in ACTIVATIONS:
        raise InputError(f"activation {activation_name} cannot be saved; "
                         f"one of {', '.join(ACTIVATIONS)}")
    return {
        "format": FORMAT, "version": VERSION, "algorithm": "SAC",
        "policy_class": type(model.policy).__name__,
        "observation_space": _space_json(model.observation_space, "observation_space"),
        "action_space": _box_json(model.action_space, "action_space"),
        "net_arch": kwargs.get("net_arch", [256, 256]),
        "activation": activation_name,
        "n_critics": int(model.policy.critic.n_critics),
        "share_features_extractor": bool(model.policy.share_features_extractor),
        "gamma": float(model.gamma),
        "skill": skill,
        "weights": weights_name,
    }


def _weights(model: SAC) -> dict[str, Any]:
    """Actor and critic tensors; the target critic is only for training (and equal in role
    to the critic at inference), so it is left out: a third of the size."""
    return {k: v.detach().cpu().clone() for k, v in model.policy.state_dict().items()
            if not k.startswith("critic_target.")}


def save_policy(model: SAC, path: Path | str, overwrite: bool = False, **skill: Any) -> Path:
    """Write ``model`` as ``path`` (``.json``) and its weights beside it (``.pt``), atomically.

    Both files are checked before anything is written, written under hidden partial names
    and then renamed, weights first: an interrupted save leaves no half file under a real
    name, and a description never names weights it was not written with (the SHA-256
    would tell).
    """
    import torch

    target = Path(path)
    if target.suffix != ".json":
        raise InputError(f"a policy is saved as a .json description (and a .pt beside it), "
                         f"got {target}")
    weights = target.with_suffix(".pt")
    existing = [str(f) for f in (target, weights) if f.exists()]
    if existing and not overwrite:
        raise RefusingToOverwrite(f"{' and '.join(existing)} already exist(s); "
                                  "pass --force to replace")
    target.parent.mkdir(parents=True, exist_ok=True)
    description = describe(model, weights.name, **skill)
    partial_weights = target.with_name(f".{weights.name}.partial")
    partial_json = target.with_name(f".{target.name}.partial")
    try:
        torch.save(_weights(model), partial_weights)
        description["weights_sha256"] = _sha256(partial_weights)
        partial_json.write_text(json.dumps(description, indent=1) + "\n", encoding="utf-8")
        os.replace(partial_weights, weights)
        os.replace(partial_json, target)
    finally:
        partial_weights.unlink(missing_ok=True)
        partial_json.unlink(missing_ok=True)
    return target


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ---- reading ---------------------------------------------------------------------------

class _Fields:
    """Reads a JSON object's fields, refusing a wrong type with the field's path."""

    def __init__(self, source: Path) -> None:
        self.source = source

    def error(self, where: str, expected: str) -> FileFormatError:
        return FileFormatError(f"{self.source}: {where}: expected {expected}")

    def get(self, obj: dict[str, Any], key: str, where: str) -> Any:
        if key not in obj:
            raise FileFormatError(f"{self.source}: {where}{key}: missing")
        return obj[key]

    def number(self, value: Any, where: str) -> float:
        if (not isinstance(value, (int, float)) or isinstance(value, bool)
                or not math.isfinite(value)):
            raise self.error(where, "a finite number")
        return float(value)

    def count(self, value: Any, where: str) -> int:
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise self.error(where, "a positive integer")
        return value

    def string(self, value: Any, where: str, choices: tuple[str, ...] = ()) -> str:
        if not isinstance(value, str) or (choices and value not in choices):
            raise self.error(where, " or ".join(repr(c) for c in choices) or "a string")
        return value

    def obj(self, value: Any, where: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.error(where, "an object")
        return value

    def box(self, value: Any, where: str) -> spaces.Box:
        box = self.obj(value, where)
        self.string(self.get(box, "type", f"{where}."), f"{where}.type", ("Box",))
        dtype = self.string(self.get(box, "dtype", f"{where}."), f"{where}.dtype",
                            ("float32", "float64"))
        bounds = []
        for key in ("low", "high"):
            items = self.get(box, key, f"{where}.")
            if not isinstance(items, list) or not items:
                raise self.error(f"{where}.{key}", "a non-empty list of numbers")
            bounds.append([self.number(x, f"{where}.{key}[{i}]") for i, x in enumerate(items)])
        low, high = bounds
        if len(low) != len(high) or any(a > b for a, b in zip(low, high, strict=False)):
            raise self.error(f"{where}.high", "as many bounds as low, none below low's")
        return spaces.Box(np.array(low, dtype=dtype), np.array(high, dtype=dtype),
                          dtype=np.dtype(dtype).type)

    def space(self, value: Any, where: str) -> spaces.Space[Any]:
        space = self.obj(value, where)
        if space.get("type") != "Dict":
            return self.box(space, where)
        items = self.get(space, "spaces", f"{where}.")
        if not isinstance(items, list) or not items:
            raise self.error(f"{where}.spaces", "a non-empty list of named Box spaces")
        named: OrderedDict[str, spaces.Space[Any]] = OrderedDict()
        for i, item in enumerate(items):
            at = f"{where}.spaces[{i}]"
            name = self.string(self.get(self.obj(item, at), "name", f"{at}."), f"{at}.name")
            if name in named:
                raise self.error(f"{at}.name", f"a name not used before ({name!r} is)")
            named[name] = self.box({k: v for k, v in item.items() if k != "name"}, at)
        return spaces.Dict(named)

    def net_arch(self, value: Any, where: str) -> list[int] | dict[str, list[int]]:
        def layers(items: Any, at: str) -> list[int]:
            if not isinstance(items, list):
                raise self.error(at, "a list of layer sizes")
            return [self.count(x, f"{at}[{i}]") for i, x in enumerate(items)]

        if isinstance(value, dict):
            if set(value) != {"pi", "qf"}:
                raise self.error(where, 'a list of layer sizes or {"pi": [...], "qf": [...]}')
            return {k: layers(value[k], f"{where}.{k}") for k in ("pi", "qf")}
        return layers(value, where)


def read_description(path: Path | str) -> dict[str, Any]:
    """The validated description at ``path``: spaces as gymnasium spaces, numbers checked,
    and ``weights`` resolved to a path beside it. Any fault names the file and field."""
    source = Path(path)
    if not source.is_file():
        raise NoSuchFile(f"{source}: no such policy file; train one with `ltl2pddl train-skill`")
    try:
        raw = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise UnreadableFile(f"{source}: cannot read it ({exc})") from exc
    except (json.JSONDecodeError, RecursionError) as exc:
        raise FileFormatError(f"{source}: not a JSON policy description ({exc})") from exc
    f = _Fields(source)
    data = f.obj(raw, "the top level")
    f.string(f.get(data, "format", ""), "format", (FORMAT,))
    version = f.get(data, "version", "")
    if version != VERSION:
        raise f.error("version", f"{VERSION} (this version of ltl2pddl reads no other)")
    f.string(f.get(data, "algorithm", ""), "algorithm", ("SAC",))
    policy_class = f.string(f.get(data, "policy_class", ""), "policy_class",
                            ("MultiInputPolicy", "MlpPolicy"))
    observation = f.space(f.get(data, "observation_space", ""), "observation_space")
    if (policy_class == "MultiInputPolicy") != isinstance(observation, spaces.Dict):
        raise f.error("policy_class", "MultiInputPolicy for a Dict observation space and "
                      "MlpPolicy for a Box")
    weights = f.string(f.get(data, "weights", ""), "weights")
    if Path(weights).name != weights or weights in ("", ".", ".."):
        raise f.error("weights", "a file name beside the description (no folders)")
    digest = f.string(f.get(data, "weights_sha256", ""), "weights_sha256")
    skill = f.obj(data.get("skill", {}), "skill")
    gamma = f.get(data, "gamma", "")
    if f.number(gamma, "gamma") <= 0 or gamma >= 1:
        raise f.error("gamma", "a number in (0, 1)")
    share = f.get(data, "share_features_extractor", "")
    if not isinstance(share, bool):
        raise f.error("share_features_extractor", "a boolean")
    return {
        "policy_class": policy_class,
        "observation_space": observation,
        "action_space": f.box(f.get(data, "action_space", ""), "action_space"),
        "net_arch": f.net_arch(f.get(data, "net_arch", ""), "net_arch"),
        "activation": f.string(f.get(data, "activation", ""), "activation", ACTIVATIONS),
        "n_critics": f.count(f.get(data, "n_critics", ""), "n_critics"),
        "share_features_extractor": share,
        "gamma": gamma,
        "skill": {k: (f.number(v, f"skill.{k}") if not isinstance(v, str) else v)
                  for k, v in skill.items()},
        "weights": source.with_name(weights),
        "weights_sha256": digest,
    }


def weights_file(description: dict[str, Any], path: Path | str) -> Path:
    """The weights a description names, refused if missing or not the ones it was saved
    with (a ``.pt`` from another save would load, with the wrong behaviour)."""
    weights: Path = description["weights"]
    if not weights.is_file():
        raise NoSuchFile(f"{weights}: no such file (the weights named by {path})")
    if _sha256(weights) != description["weights_sha256"]:
        raise FileFormatError(f"{weights}: does not match {path} (weights_sha256 differs): "
                              "the two files come from different saves")
    return weights


def build(description: dict[str, Any]) -> SAC:
    """An untrained SAC model with the described architecture, on the CPU."""
    import torch
    from stable_baselines3 import SAC

    env = _SpacesOnly(description["observation_space"], description["action_space"])
    kwargs = {"net_arch": description["net_arch"],
              "activation_fn": getattr(torch.nn, description["activation"]),
              "n_critics": description["n_critics"],
              "share_features_extractor": description["share_features_extractor"]}
    return SAC(description["policy_class"], env, policy_kwargs=kwargs,
               gamma=description["gamma"], buffer_size=1, learning_starts=0, device="cpu")


def load_policy(path: Path | str) -> tuple[SAC, dict[str, Any]]:
    """Rebuild the model described at ``path`` and load its weights without unpickling;
    also returns the description's ``skill`` settings."""
    import torch

    description = read_description(path)
    weights = weights_file(description, path)
    try:
        tensors = torch.load(weights, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a file that is no state dict
        raise FileFormatError(f"{weights}: not a torch state dict ({exc})") from exc
    model = build(description)
    expected = {k: v for k, v in model.policy.state_dict().items()
                if not k.startswith("critic_target.")}
    if not isinstance(tensors, dict):
        raise FileFormatError(f"{weights}: expected a dict of tensors")
    for key, tensor in expected.items():
        got = tensors.get(key)
        if not isinstance(got, torch.Tensor) or got.shape != tensor.shape:
            what = "missing" if got is None else f"shape {tuple(getattr(got, 'shape', ()))}"
            raise FileFormatError(f"{weights}: tensor {key}: expected shape "
                                  f"{tuple(tensor.shape)} as {path} describes, got {what}")
    extra = sorted(set(tensors) - set(expected))
    if extra:
        raise FileFormatError(f"{weights}: tensor {extra[0]}: not part of the network "
                              f"{path} describes")
    state = dict(tensors)
    state.update({f"critic_target.{k[len('critic.'):]}": v for k, v in tensors.items()
                  if k.startswith("critic.")})
    model.policy.load_state_dict(state)
    model.policy.set_training_mode(False)
    return model, description["skill"]


def load_sb3_zip(path: Path | str) -> SAC:
    """An SB3 SAC zip through SB3's own loader. It unpickles: for trusted files only."""
    from stable_baselines3 import SAC

    source = Path(path)
    if not zipfile.is_zipfile(source):
        raise FileFormatError(f"{source} is not an SB3 policy (.zip) file")
    # HerReplayBuffer refuses to be rebuilt without an env, and acting needs no buffer.
    return SAC.load(source, device="cpu",
                    custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {},
                                    "buffer_size": 1})


def convert_sb3_zip(source: Path | str, target: Path | str, overwrite: bool = False,
                    **skill: Any) -> Path:
    """Load a trusted SB3 zip once and save it in this format (``target``: the ``.json``)."""
    return save_policy(load_sb3_zip(source), target, overwrite=overwrite, **skill)


_TRUSTED_COPIES: list[tempfile.TemporaryDirectory[str]] = []


def trusted_copy(source: Path | str, **skill: Any) -> Path:
    """A trusted SB3 zip converted into a private temporary folder, removed at exit.

    The command line converts a ``--trust-policy`` zip up front so that every process
    (parallel collection spawns its own) then loads the safe format: the trust given for
    one file does not have to travel to them.
    """
    folder = tempfile.TemporaryDirectory(prefix="ltl2pddl-policy-")
    _TRUSTED_COPIES.append(folder)
    return convert_sb3_zip(source, Path(folder.name) / f"{Path(source).stem}.json", **skill)
