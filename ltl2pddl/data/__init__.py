"""Transitions collected from a world, and the datasets that hold them."""
