"""Precondition learners: one interface (``base``), the intersect baseline, the logic network."""
