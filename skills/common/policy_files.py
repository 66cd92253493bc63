"""Policy files that load without unpickling: a JSON description plus torch weights.

An SB3 ``.zip`` keeps its settings as pickles, so loading one from elsewhere can run any
code its author wrote. A policy here is instead two files side by side:

- ``NAME.json``: what is needed to rebuild the network (algorithm, policy class, the
  observation and action spaces, ``net_arch``, activation, gamma, and whatever else the
  algorithm needs), the skill's own settings, and the weights' SHA-256;
- ``NAME.pt``: the network's tensors as a plain state dict, read with
  ``torch.load(..., weights_only=True)``, which builds tensors and nothing else.

This module holds what does not depend on the algorithm: the space and field readers
(every fault names the file and the field), the two-file atomic save, the checksum, and
the weights-only load that checks every tensor against the network it goes into. Each
algorithm's own module (``skills.blocks.policy_files`` for SAC, ``skills.room.policy_file``
for DQN) describes, rebuilds and fills its model with these.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import warnings
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import (
    FileFormatError,
    NoSuchFile,
    RefusingToOverwrite,
    UnreadableFile,
    atomic_write_bytes,
    atomic_write_text,
)

if TYPE_CHECKING:
    import torch

FORMAT = "ltl2pddl-sb3-policy"
VERSION = 1
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU")
"""``torch.nn`` activations a description may name (a name, never an importable path)."""

MAX_LAYERS = 32
MAX_LAYER_WIDTH = 16384
MAX_PARAMETERS = 50_000_000
"""Bounds on a described network, checked before anything is built: a description asking
for ``[1000000000]`` had torch try to allocate 4.6 TB. Ours use two layers of 64-256
(70,000 weights at most)."""

UNTRUSTED_ZIP = ("its settings are Python pickles, which can run code when loaded; pass "
                 "--trust-policy (trust=True in Python) if you trust where it came from")


class SpacesOnly(gym.Env[Any, Any]):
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

def box_json(box: spaces.Space[Any], where: str) -> dict[str, Any]:
    """A one-dimensional ``Box`` as JSON (bounds as plain numbers)."""
    if not isinstance(box, spaces.Box) or len(box.shape) != 1:
        raise InputError(f"{where}: only one-dimensional Box spaces can be saved, got {box}")
    return {"type": "Box", "low": [float(x) for x in box.low],
            "high": [float(x) for x in box.high], "dtype": str(box.dtype)}


def space_json(space: spaces.Space[Any], where: str) -> dict[str, Any]:
    """A ``Box``, a ``Dict`` of ``Box`` es or a ``Discrete`` space as JSON."""
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": [{"name": name, **box_json(sub, f"{where}.{name}")}
                                           for name, sub in space.spaces.items()]}
    if isinstance(space, spaces.Discrete):
        if int(space.start) != 0:
            raise InputError(f"{where}: only Discrete spaces starting at 0 can be saved")
        return {"type": "Discrete", "n": int(space.n)}
    return box_json(space, where)


def activation_name(policy_kwargs: Mapping[str, Any]) -> str:
    """The name of the activation in SB3 ``policy_kwargs`` (ReLU when none is given, as
    SB3's default), refused unless it is one a description may name."""
    activation = policy_kwargs.get("activation_fn")
    name = "ReLU" if activation is None else activation.__name__
    if name not in ACTIVATIONS:
        raise InputError(f"activation {name} cannot be saved; one of {', '.join(ACTIVATIONS)}")
    return name


def check_target(path: Path | str, overwrite: bool) -> Path:
    """The ``.json`` target of a save, refused (before any work) if it is no ``.json`` or
    its description or weights exist and ``overwrite`` is not set."""
    target = Path(path)
    if target.suffix != ".json":
        raise InputError(f"a policy is saved as a .json description (and a .pt beside it), "
                         f"got {target}")
    existing = [str(f) for f in (target, target.with_suffix(".pt")) if f.exists()]
    if existing and not overwrite:
        raise RefusingToOverwrite(f"{' and '.join(existing)} already exist(s); "
                                  "pass --force to replace")
    return target


def save_files(description: dict[str, Any], tensors: Mapping[str, torch.Tensor],
               path: Path | str, overwrite: bool = False) -> Path:
    """Write ``description`` as ``path`` (``.json``) and ``tensors`` beside it (``.pt``).

    Both files are checked before anything is written and each is written atomically,
    weights first: an interrupted save leaves no half file under a real name, and a
    description never names weights it was not written with (the SHA-256 would tell).
    """
    import torch

    target = check_target(path, overwrite)
    weights = target.with_suffix(".pt")
    buffer = io.BytesIO()
    torch.save(dict(tensors), buffer)
    data = buffer.getvalue()
    document = {**description, "weights": weights.name,
                "weights_sha256": hashlib.sha256(data).hexdigest()}
    atomic_write_bytes(weights, data, overwrite=overwrite)
    atomic_write_text(target, json.dumps(document, indent=1) + "\n", overwrite=overwrite)
    return target


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ---- reading ---------------------------------------------------------------------------

class Fields:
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

    def boolean(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(where, "a boolean")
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

    def discrete(self, value: Any, where: str) -> spaces.Discrete:
        space = self.obj(value, where)
        self.string(self.get(space, "type", f"{where}."), f"{where}.type", ("Discrete",))
        return spaces.Discrete(self.count(self.get(space, "n", f"{where}."), f"{where}.n"))

    def space(self, value: Any, where: str) -> spaces.Space[Any]:
        """A ``Box`` or a ``Dict`` of named ``Box`` es (observation spaces)."""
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

    def net_arch(self, value: Any, where: str, heads: tuple[str, ...] = ()
                 ) -> list[int] | dict[str, list[int]]:
        """Layer sizes, or (if ``heads`` are given, e.g. SAC's ``pi`` and ``qf``) one list
        per head."""
        def layers(items: Any, at: str) -> list[int]:
            if not isinstance(items, list):
                raise self.error(at, "a list of layer sizes")
            if len(items) > MAX_LAYERS:
                raise self.error(at, f"at most {MAX_LAYERS} layers, got {len(items)}")
            sizes = [self.count(x, f"{at}[{i}]") for i, x in enumerate(items)]
            for i, size in enumerate(sizes):
                if size > MAX_LAYER_WIDTH:
                    raise self.error(f"{at}[{i}]", f"a layer of at most {MAX_LAYER_WIDTH} "
                                     f"units, got {size}")
            return sizes

        if isinstance(value, dict) and heads:
            if set(value) != set(heads):
                shape = ", ".join(f'"{h}": [...]' for h in heads)
                raise self.error(where, f"a list of layer sizes or {{{shape}}}")
            return {k: layers(value[k], f"{where}.{k}") for k in heads}
        return layers(value, where)

    def skill(self, value: Any, where: str) -> dict[str, float | str]:
        """A skill's settings: a flat object of numbers and strings."""
        return {k: (self.number(v, f"{where}.{k}") if not isinstance(v, str) else v)
                for k, v in self.obj(value, where).items()}


def read_json_object(path: Path | str) -> tuple[Fields, dict[str, Any]]:
    """The top-level JSON object of the description at ``path``, with a field reader."""
    source = Path(path)
    if not source.is_file():
        raise NoSuchFile(f"{source}: no such policy file; train one with `ltl2pddl train-skill`")
    try:
        raw = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise UnreadableFile(f"{source}: cannot read it ({exc})") from exc
    except (json.JSONDecodeError, RecursionError) as exc:
        raise FileFormatError(f"{source}: not a JSON policy description ({exc})") from exc
    f = Fields(source)
    return f, f.obj(raw, "the top level")


def read_common(path: Path | str, algorithms: tuple[str, ...],
                policy_classes: tuple[str, ...], heads: tuple[str, ...] = ()
                ) -> tuple[Fields, dict[str, Any], dict[str, Any]]:
    """The fields every description has, validated: format and version, algorithm (one
    of ``algorithms``), policy class, observation space, weights and checksum, skill,
    gamma, ``net_arch`` and activation. Returns the field reader and the raw object too,
    for the algorithm's own fields."""
    source = Path(path)
    f, data = read_json_object(source)
    f.string(f.get(data, "format", ""), "format", (FORMAT,))
    version = f.get(data, "version", "")
    if version != VERSION:
        raise f.error("version", f"{VERSION} (this version of ltl2pddl reads no other)")
    algorithm = f.string(f.get(data, "algorithm", ""), "algorithm", algorithms)
    policy_class = f.string(f.get(data, "policy_class", ""), "policy_class", policy_classes)
    observation = f.space(f.get(data, "observation_space", ""), "observation_space")
    if (policy_class == "MultiInputPolicy") != isinstance(observation, spaces.Dict):
        raise f.error("policy_class", "MultiInputPolicy for a Dict observation space and "
                      "MlpPolicy for a Box")
    weights = f.string(f.get(data, "weights", ""), "weights")
    if Path(weights).name != weights or weights in ("", ".", ".."):
        raise f.error("weights", "a file name beside the description (no folders)")
    digest = f.string(f.get(data, "weights_sha256", ""), "weights_sha256")
    skill = f.skill(data.get("skill", {}), "skill")
    gamma = f.get(data, "gamma", "")
    if f.number(gamma, "gamma") <= 0 or gamma >= 1:
        raise f.error("gamma", "a number in (0, 1)")
    common = {
        "algorithm": algorithm,
        "policy_class": policy_class,
        "observation_space": observation,
        "net_arch": f.net_arch(f.get(data, "net_arch", ""), "net_arch", heads),
        "activation": f.string(f.get(data, "activation", ""), "activation", ACTIVATIONS),
        "gamma": gamma,
        "skill": skill,
        "weights": source.with_name(weights),
        "weights_sha256": digest,
    }
    least = least_parameters(common)
    if least > MAX_PARAMETERS:
        raise f.error("net_arch", f"a network of at most {MAX_PARAMETERS:,} weights; "
                      f"{common['net_arch']} has at least {least:,}")
    return f, data, common


def weights_file(description: dict[str, Any], path: Path | str) -> Path:
    """The weights a description names, refused if missing, not the ones it was saved
    with (a ``.pt`` from another save would load, with the wrong behaviour), or too small
    for the network it describes (checked before anything is built)."""
    weights: Path = description["weights"]
    if not weights.is_file():
        raise NoSuchFile(f"{weights}: no such file (the weights named by {path})")
    if sha256(weights) != description["weights_sha256"]:
        raise FileFormatError(f"{weights}: does not match {path} (weights_sha256 differs): "
                              "the two files come from different saves")
    least = least_parameters(description)
    size = weights.stat().st_size
    if 4 * least > size:
        raise FileFormatError(
            f"{path}: net_arch {description['net_arch']} describes a network of at least "
            f"{least:,} weights ({4 * least:,} bytes as float32), and {weights.name} holds "
            f"{size:,} bytes: the description does not describe these weights")
    return weights


def least_parameters(description: dict[str, Any]) -> int:
    """A lower bound on the weights of the described network: each head's chain of layers
    from the observation, counted once (critics, biases and output layers left out)."""
    width = spaces.flatdim(description["observation_space"])
    arch = description["net_arch"]
    heads = arch.values() if isinstance(arch, dict) else [arch]
    total = 0
    for layers in heads:
        sizes = [width, *layers]
        total += sum(a * b for a, b in zip(sizes, sizes[1:], strict=False))
    return total


def check_weights(description: dict[str, Any], path: Path | str) -> Path:
    """``weights_file``, and the weights read with torch's safe loader: a pickle that holds
    objects is refused at the door, not when a worker loads it half a minute later."""
    weights = weights_file(description, path)
    safe_state_dict(weights)
    return weights


def safe_state_dict(weights: Path) -> dict[str, torch.Tensor]:
    """The tensors of ``weights``, read without unpickling anything but tensors."""
    import torch

    try:
        with warnings.catch_warnings():  # torch warns about pickle protocols on stderr
            warnings.simplefilter("ignore")
            tensors = torch.load(weights, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a file that is no state dict
        # torch's own message runs to a dozen lines about weights_only; one says enough
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()),
                     type(exc).__name__)
        raise FileFormatError(f"{weights}: not a plain torch state dict of tensors; torch's "
                              f"safe loader refused it ({first[:200]})") from None
    if not isinstance(tensors, dict):
        raise FileFormatError(f"{weights}: expected a dict of tensors")
    return tensors


def load_tensors(description: dict[str, Any], path: Path | str,
                 expected: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The described weights, read without unpickling and checked against ``expected``
    (the tensors of the freshly built network): every one present with its shape, and
    none that the network does not have."""
    import torch

    weights = weights_file(description, path)
    tensors = safe_state_dict(weights)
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
    return dict(tensors)


def fill_policy(model: Any, tensors: Mapping[str, Any], online: str, target: str) -> None:
    """Load ``tensors`` into ``model.policy`` for acting: the files keep only the online
    network (``online``, e.g. ``critic`` or ``q_net``), so its target copy (``target``)
    gets the same weights."""
    prefix = f"{online}."
    state = dict(tensors)
    state.update({f"{target}.{k[len(prefix):]}": v for k, v in tensors.items()
                  if k.startswith(prefix)})
    model.policy.load_state_dict(state)
    model.policy.set_training_mode(False)
