"""The application layer: the command line, its domains and the benchmarks.

The only part of ltl2pddl that imports ``learners`` and ``skills``; everything below it
works on any world and any learned model.
"""
