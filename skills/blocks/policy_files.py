"""SAC policy files that load without unpickling: a JSON description plus torch weights.

The file format, its readers and the weights-only load are shared with the other domains'
policies (``skills.common.policy_files``); this module adds what is SAC's own:

- the description also holds the number of critics and whether actor and critic share
  their features extractor, and the skill's settings (its success threshold);
- the weights are the actor's and critic's tensors. The target critic is a copy of the
  critic, and optimizers and the replay buffer are not kept: only what acting and the
  critic's costs need is restored.

The loader rebuilds the SB3 SAC model from the description (with an env that only
carries the spaces, so no simulator is opened) and loads the tensors into it.

A file from elsewhere that is an SB3 zip is refused unless the caller trusts it
(``trust=True``, ``--trust-policy``); ``convert_sb3_zip`` turns a trusted zip into this
format once.
"""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError
from skills.common.policy_files import (
    ACTIVATIONS,
    FORMAT,
    UNTRUSTED_ZIP,
    VERSION,
    SpacesOnly,
    activation_name,
    box_json,
    check_target,
    fill_policy,
    load_tensors,
    read_common,
    save_files,
    space_json,
    weights_file,
)

if TYPE_CHECKING:
    from stable_baselines3 import SAC

__all__ = [
    "ACTIVATIONS", "FORMAT", "UNTRUSTED_ZIP", "VERSION", "build", "convert_sb3_zip",
    "describe", "load_policy", "load_sb3_zip", "read_description", "save_policy",
    "trusted_copy", "weights_file",
]


def describe(model: SAC, weights_name: str, **skill: Any) -> dict[str, Any]:
    """The JSON description of ``model`` (``skill``: settings of the skill it drives)."""
    kwargs = dict(model.policy_kwargs)
    if kwargs.get("use_sde"):
        raise InputError("policies with state-dependent exploration (use_sde) are not supported")
    return {
        "format": FORMAT, "version": VERSION, "algorithm": "SAC",
        "policy_class": type(model.policy).__name__,
        "observation_space": space_json(model.observation_space, "observation_space"),
        "action_space": box_json(model.action_space, "action_space"),
        "net_arch": kwargs.get("net_arch", [256, 256]),
        "activation": activation_name(kwargs),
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
    """Write ``model`` as ``path`` (``.json``) and its weights beside it (``.pt``), atomically
    (see ``skills.common.policy_files.save_files``); existing files are kept unless
    ``overwrite``."""
    target = check_target(path, overwrite)
    description = describe(model, target.with_suffix(".pt").name, **skill)
    return save_files(description, _weights(model), target, overwrite=overwrite)


def read_description(path: Path | str) -> dict[str, Any]:
    """The validated description at ``path``: spaces as gymnasium spaces, numbers checked,
    and ``weights`` resolved to a path beside it. Any fault names the file and field."""
    f, data, description = read_common(path, ("SAC",), ("MultiInputPolicy", "MlpPolicy"),
                                       heads=("pi", "qf"))
    share = f.boolean(f.get(data, "share_features_extractor", ""), "share_features_extractor")
    description.update(
        action_space=f.box(f.get(data, "action_space", ""), "action_space"),
        n_critics=_critics(f, f.get(data, "n_critics", "")),
        share_features_extractor=share,
    )
    return description


MAX_CRITICS = 16
"""SAC uses 2; more than this is no policy we wrote, and each costs a network."""


def _critics(f: Any, value: Any) -> int:
    count = int(f.count(value, "n_critics"))
    if count > MAX_CRITICS:
        raise f.error("n_critics", f"at most {MAX_CRITICS} critics, got {count}")
    return count


def build(description: dict[str, Any]) -> SAC:
    """An untrained SAC model with the described architecture, on the CPU."""
    import torch
    from stable_baselines3 import SAC

    env = SpacesOnly(description["observation_space"], description["action_space"])
    kwargs = {"net_arch": description["net_arch"],
              "activation_fn": getattr(torch.nn, description["activation"]),
              "n_critics": description["n_critics"],
              "share_features_extractor": description["share_features_extractor"]}
    return SAC(description["policy_class"], env, policy_kwargs=kwargs,
               gamma=description["gamma"], buffer_size=1, learning_starts=0, device="cpu")


def load_policy(path: Path | str) -> tuple[SAC, dict[str, Any]]:
    """Rebuild the model described at ``path`` and load its weights without unpickling;
    also returns the description's ``skill`` settings."""
    description = read_description(path)
    weights_file(description, path)  # sized against the network before it is built
    model = build(description)
    tensors = load_tensors(description, path, _weights(model))
    fill_policy(model, tensors, "critic", "critic_target")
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
