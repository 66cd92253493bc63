"""Planners: the engine registry, solve and validate in a worker, BFS, value iteration."""
