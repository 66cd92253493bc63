"""The benchmarks behind ``ltl2pddl bench``: each prints its figures and writes its tables."""
