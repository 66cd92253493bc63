"""The Room controller's DQN as a policy file: a JSON description plus weights-only tensors.

The format is the one every policy of this project uses (``skills.common.policy_files``):
nothing is unpickled. DQN's description adds its discrete action space, and the skill
settings name the local view the network was trained on (``OBSERVATION_ID``, the room
sizes it covers), so that weights of another encoding are refused instead of acting on
numbers that mean something else. Only the Q-network is stored: the target network is a
copy of it, used in training only.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from gymnasium import spaces

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError, NoSuchFile
from skills.common.policy_files import (
    FORMAT,
    VERSION,
    SpacesOnly,
    activation_name,
    check_target,
    check_weights,
    fill_policy,
    load_tensors,
    read_common,
    save_files,
    space_json,
    weights_file,
)
from skills.room.local_view import (
    MAX_ROOM_SIZE,
    MIN_ROOM_SIZE,
    OBSERVATION_ID,
    OBSERVATION_SIZE,
)

if TYPE_CHECKING:
    import torch
    from stable_baselines3 import DQN

DEFAULT_POLICY = Path(__file__).parent / "data" / "room_dqn.json"
"""The shipped controller (``train_room_controller`` and ``save_room_policy`` remake it)."""


def describe(model: DQN, weights_name: str, **skill: Any) -> dict[str, Any]:
    """The JSON description of ``model``; ``skill`` adds the run's settings to the view's."""
    kwargs = dict(model.policy_kwargs)
    return {
        "format": FORMAT, "version": VERSION, "algorithm": "DQN",
        # SB3 names DQN's MLP policy class DQNPolicy and registers it as "MlpPolicy"
        "policy_class": {"DQNPolicy": "MlpPolicy"}.get(type(model.policy).__name__,
                                                       type(model.policy).__name__),
        "observation_space": space_json(model.observation_space, "observation_space"),
        "action_space": space_json(model.action_space, "action_space"),
        "net_arch": list(kwargs.get("net_arch", [64, 64])),
        "activation": activation_name(kwargs),
        "gamma": float(model.gamma),
        "skill": {"observation": OBSERVATION_ID, "min_room_size": MIN_ROOM_SIZE,
                  "max_room_size": MAX_ROOM_SIZE, **skill},
        "weights": weights_name,
    }


def _weights(model: DQN) -> dict[str, torch.Tensor]:
    return {k: v.detach().cpu().clone() for k, v in model.policy.state_dict().items()
            if not k.startswith("q_net_target.")}


def save_room_policy(model: DQN, path: Path | str = DEFAULT_POLICY, overwrite: bool = False,
                     **skill: Any) -> Path:
    """Write ``model`` as ``path`` (``.json``) with its ``.pt`` weights beside it, atomically;
    existing files are kept unless ``overwrite``. ``skill``: numbers or strings to record
    (training steps, seed, measured figures)."""
    target = check_target(path, overwrite)
    description = describe(model, target.with_suffix(".pt").name, **skill)
    return save_files(description, _weights(model), target, overwrite=overwrite)


def read_room_description(path: Path | str) -> dict[str, Any]:
    """The validated description at ``path``, refused unless it describes this view's
    DQN: the observation encoding and its size, four actions."""
    source = Path(path)
    f, data, description = read_common(source, ("DQN",), ("MlpPolicy",))
    description["action_space"] = f.discrete(f.get(data, "action_space", ""), "action_space")
    if description["action_space"].n != 4:
        raise f.error("action_space.n", "4 (up, down, left, right)")
    observation = description["observation_space"]
    if not isinstance(observation, spaces.Box) or observation.shape != (OBSERVATION_SIZE,):
        raise f.error("observation_space", f"a Box of {OBSERVATION_SIZE} cells (the local view)")
    skill = description["skill"]
    if skill.get("observation") != OBSERVATION_ID:
        raise f.error("skill.observation", f"{OBSERVATION_ID!r} (the view this version builds)")
    return description


def build(description: dict[str, Any]) -> DQN:
    """An untrained DQN with the described architecture, on the CPU."""
    import torch
    from stable_baselines3 import DQN

    env = SpacesOnly(description["observation_space"], description["action_space"])
    kwargs = {"net_arch": description["net_arch"],
              "activation_fn": getattr(torch.nn, description["activation"])}
    return DQN(description["policy_class"], env, policy_kwargs=kwargs,
               gamma=description["gamma"], buffer_size=1, learning_starts=0, device="cpu")


def load_room_policy(path: Path | str | None = None) -> DQN:
    """The shipped (or described) controller's DQN, rebuilt and filled without unpickling."""
    source = Path(DEFAULT_POLICY if path is None else path)
    if source.suffix == ".pt":
        source = source.with_suffix(".json")
    if source.suffix != ".json":
        raise FileFormatError(f"{source}: expected a policy description (.json)")
    description = read_room_description(source)
    weights_file(description, source)  # sized against the network before it is built
    model = build(description)
    tensors = load_tensors(description, source, _weights(model))
    fill_policy(model, tensors, "q_net", "q_net_target")
    return model


def room_policy_argument(path: str | None) -> str | None:
    """A command line's ``--policy`` for Room, checked before any work: a description of
    this view's DQN with its weights beside it (``check_policy_file``). SB3 zips are
    refused, trusted or not: a Room policy is only ever written by ``train-skill --domain
    room``, which writes the safe format. ``None`` stays ``None`` (the shipped policy)."""
    if path is None:
        return None
    source = Path(path)
    if source.suffix == ".pt" or (source.suffix == "" and source.with_suffix(".json").is_file()):
        source = source.with_suffix(".json")
    if source.is_dir():
        raise InputError(f"--policy {path}: is a folder, not a policy file")
    if not source.is_file():
        raise NoSuchFile(f"--policy {path}: no such policy file; train one with "
                         "`ltl2pddl train-skill --domain room`")
    if source.suffix != ".json":
        raise FileFormatError(f"--policy {path}: a Room policy is a description (.json) with "
                              "its .pt weights beside it, as `ltl2pddl train-skill --domain "
                              "room` writes it")
    check_policy_file(source)
    return str(source)


def check_policy_file(path: Path | str) -> None:
    """Refuse a description that is not this view's DQN, or whose weights are missing,
    from another save, too small for it or not a plain state dict (torch's safe loader
    reads them; no network is built)."""
    source = Path(path)
    if source.suffix == ".pt":
        source = source.with_suffix(".json")
    check_weights(read_room_description(source), source)
