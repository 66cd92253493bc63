"""Value iteration over the product MDP (the paper's Algorithm 1), and as a UP engine."""
