"""Planners: the engine registry, solve and validate in a forked child, BFS, value iteration."""
