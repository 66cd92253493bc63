"""What the skills of several domains share: safe policy files and a training progress bar.

Blocks (SAC) and Room (DQN) both save stable-baselines3 networks; keeping one file format
and one loader means one place where "nothing is unpickled" has to hold.
"""
