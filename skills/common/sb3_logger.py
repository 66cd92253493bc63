"""A logger for stable-baselines3 models that writes nothing anywhere.

With ``verbose=0`` and no ``tensorboard_log``, SB3's default logger still makes a folder
``SB3-<date>`` in the system's temp directory on every ``learn`` call, and never writes
to it: a test run left dozens behind. Our training loops report progress with their own
bars (``skills.common.progress``), so the model gets a logger without outputs.
"""

from __future__ import annotations

from typing import Any


def silence(model: Any) -> Any:
    """``model`` with a logger that has no outputs (``set_logger``), so that ``learn``
    creates no folder; returned for chaining."""
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))
    return model
