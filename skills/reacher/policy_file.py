"""The Reacher's reaching policy as a policy file: a JSON description plus weights-only tensors.

The format is the one every policy of this project uses (``skills.common.policy_files``),
with SAC's description and weights as the Panda's reaching policy has them
(``skills.blocks.policy_files``): nothing is unpickled. The skill settings name what the
network's numbers mean, so that weights trained for something else are refused instead of
acting on them:

- ``observation``: the network's input encoding (``skills.reacher.encoding``'s
  ``OBSERVATION_ID``);
- ``substeps``, ``torque_limit``, ``joint_damping``: the control step and the arm's
  dynamics it was trained under (a policy is a feedback law for one plant: with another
  damping its torques would mean other speeds).

The spaces must be ``ReacherGoalEnv``'s: an 8-number observation, 2-d goals, 2 torques.
Only ``train-skill --domain reacher`` writes these files, so SB3 zips are refused outright.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gymnasium import spaces

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError, NoSuchFile
from skills.reacher.encoding import OBSERVATION_ID

if TYPE_CHECKING:
    from stable_baselines3 import SAC

DEFAULT_POLICY = Path(__file__).parent / "data" / "reacher_sac.json"
"""The shipped policy's description; its weights are ``reacher_sac.pt`` beside it."""

OBSERVATION_SHAPES = {"observation": (8,), "achieved_goal": (2,), "desired_goal": (2,)}


def dynamics() -> dict[str, float]:
    """The control step and arm settings a policy must have been trained under."""
    from skills.reacher.arm import JOINT_DAMPING, TORQUE_LIMIT
    from skills.reacher.env import SUBSTEPS

    return {"substeps": float(SUBSTEPS), "torque_limit": TORQUE_LIMIT,
            "joint_damping": JOINT_DAMPING}


def save_reacher_policy(model: SAC, path: Path | str = DEFAULT_POLICY, overwrite: bool = False,
                        **skill: float | str) -> Path:
    """Write ``model`` as ``path`` (``.json``) with its ``.pt`` weights beside it, atomically;
    existing files are kept unless ``overwrite``. ``skill``: numbers or strings to record
    (training steps, seed, measured figures), beside the encoding and dynamics."""
    from skills.blocks.policy_files import save_policy

    reserved = sorted(set(skill) & ({"observation"} | set(dynamics())))
    if reserved:
        raise InputError(f"save_reacher_policy: {reserved[0]} is recorded from this version's "
                         "settings, not given")
    return save_policy(model, path, overwrite=overwrite, observation=OBSERVATION_ID,
                       **dynamics(), **skill)


def description_path(path: Path | str | None) -> Path:
    """The description a path means: itself, the ``.json`` beside given ``.pt`` weights (or
    beside a name without suffix); None is the shipped policy."""
    source = Path(DEFAULT_POLICY if path is None else path)
    if source.suffix == ".pt" or (source.suffix == "" and source.with_suffix(".json").is_file()):
        source = source.with_suffix(".json")
    if source.is_dir():
        raise InputError(f"{source}: is a folder, not a policy file")
    if not source.is_file():
        raise NoSuchFile(f"{source}: no such policy file; train one with "
                         "`ltl2pddl train-skill --domain reacher`")
    if source.suffix != ".json":
        raise FileFormatError(f"{source}: a Reacher policy is a description (.json) with its "
                              ".pt weights beside it, as `ltl2pddl train-skill --domain "
                              "reacher` writes it")
    return source


def read_reacher_description(path: Path | str) -> dict[str, Any]:
    """The validated description at ``path`` (see ``skills.blocks.policy_files``), refused
    unless it is a policy for this env: its spaces, encoding and dynamics."""
    from skills.blocks.policy_files import read_description
    from skills.common.policy_files import Fields

    source = Path(path)
    description = read_description(source)
    f = Fields(source)
    observation = description["observation_space"]
    if not isinstance(observation, spaces.Dict) or {
            k: s.shape for k, s in observation.spaces.items()} != OBSERVATION_SHAPES:
        raise f.error("observation_space", "the Reacher env's: a Dict of observation (8), "
                      "achieved_goal (2) and desired_goal (2)")
    action = description["action_space"]
    if action.shape != (2,) or list(action.low) != [-1.0, -1.0] or list(
            action.high) != [1.0, 1.0]:
        raise f.error("action_space", "two torques in [-1, 1]")
    skill = description["skill"]
    if skill.get("observation") != OBSERVATION_ID:
        raise f.error("skill.observation", f"{OBSERVATION_ID!r} (the encoding this version "
                      f"observes), got {skill.get('observation')!r}")
    for key, value in dynamics().items():
        got = skill.get(key)
        if not isinstance(got, float) or not math.isclose(got, value, rel_tol=1e-9):
            raise f.error(f"skill.{key}", f"{value:g} (this version's arm), got {got!r}")
    return description


def check_policy_file(path: Path | str | None) -> Path:
    """Refuse a file that is not a Reacher policy, or whose weights are missing, from
    another save, too small for it or not a plain state dict (torch's safe loader reads
    them, no network is built); the description's path if it is fine."""
    from skills.common.policy_files import check_weights

    source = description_path(path)
    check_weights(read_reacher_description(source), source)
    return source


def load_reacher_policy(path: Path | str | None = None) -> tuple[SAC, dict[str, float | str]]:
    """The shipped (or described) policy, rebuilt and filled without unpickling; also its
    ``skill`` settings."""
    from skills.blocks.policy_files import load_policy

    source = description_path(path)
    read_reacher_description(source)  # another env's policy is refused before torch builds it
    return load_policy(source)


def reacher_policy_argument(path: str | None) -> str | None:
    """A command line's ``--policy`` for the Reacher, checked before any work
    (``check_policy_file``). ``None`` stays ``None`` (the shipped policy)."""
    return None if path is None else str(check_policy_file(path))
