"""The paper's experiments: RL baselines against learned models, as resumable job sweeps."""
