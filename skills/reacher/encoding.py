"""What the Reacher's policy network reads: ``observe``'s Dict, scaled to unit size.

``skills.reacher.env.observe`` gives positions in metres (the fingertip and the goals
within 0.21 m of the shoulder) and joint speeds in rad/s (up to about 5 under the torque
limit). A network initialised for inputs of unit size sees a goal moved by the 5 mm of the
success threshold as a change of 0.005 in one input, against speeds that swing by 5. So
every position is multiplied by ``POSITION_SCALE`` and every speed by ``SPEED_SCALE``;
angles stay as their cosines and sines. Measured with the shipped training settings
(``skills.reacher.training``): 82% of reaches at 6k steps and 98% at 12k with this
encoding, 0% and 3% on the raw observation. The training env (``skills.reacher.training``) and
the controller (``skills.reacher.controllers.ReacherPolicyController``) both go through
``encode``, and ``OBSERVATION_ID`` names this encoding in policy files, so that weights
trained on another are refused.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from ltl2pddl.errors import InputError

OBSERVATION_ID = "reacher-cos-sin-q-qd-tip-scaled-v1"
"""This encoding: cos q0, sin q0, cos q1, sin q1, q0' and q1' times ``SPEED_SCALE``, tip x
and y times ``POSITION_SCALE``; goals (x, y) times ``POSITION_SCALE``. Change it whenever
``observe`` or this module changes what the numbers mean."""

POSITION_SCALE = 5.0
"""1/m: the workspace's 0.21 m become about 1."""
SPEED_SCALE = 0.2
"""s/rad: the joints' terminal speed under full torque (5 rad/s) becomes 1."""

_SCALES = {
    "observation": np.array([1, 1, 1, 1, SPEED_SCALE, SPEED_SCALE, POSITION_SCALE,
                             POSITION_SCALE], dtype=np.float32),
    "achieved_goal": np.full(2, POSITION_SCALE, dtype=np.float32),
    "desired_goal": np.full(2, POSITION_SCALE, dtype=np.float32),
}


def encode(obs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``observe``'s Dict (single, or batches of shape (n, d)) as the network reads it."""
    return {k: (np.asarray(obs[k], dtype=np.float32) * scale).astype(np.float32)
            for k, scale in _SCALES.items()}


def encoded_space(space: spaces.Space[Any]) -> spaces.Dict:
    """``ReacherGoalEnv``'s observation space, scaled as ``encode`` scales observations."""
    boxes = space.spaces if isinstance(space, spaces.Dict) else {}
    parts: dict[str, spaces.Space[Any]] = {}
    for key, scale in _SCALES.items():
        box = boxes.get(key)
        if not isinstance(box, spaces.Box) or box.shape != scale.shape:
            raise InputError(f"not the Reacher env's observation space: {space}")
        parts[key] = spaces.Box(box.low * scale, box.high * scale, dtype=np.float32)
    return spaces.Dict(parts)


def goal_distance(achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """Metres between encoded goals (single or batches)."""
    return np.linalg.norm(np.asarray(achieved, dtype=np.float64)
                          - np.asarray(desired, dtype=np.float64), axis=-1) / POSITION_SCALE
