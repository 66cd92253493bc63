"""The paper's experiments: RL baselines against learned models, as resumable job sweeps."""

PART_NAMES = ("ours", "baselines", "counterexample", "sensitivity", "physical-ours",
              "physical-baselines")
"""The sweep's parts, in the order they run (``PARTS``)."""

__all__ = ["PART_NAMES"]
