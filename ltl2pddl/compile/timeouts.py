"""The one error a compilation raises when the caller's time is up."""

from __future__ import annotations

from ltl2pddl.errors import TimeUp


class ProductTimeout(TimeUp):
    """Compiling the product ran past the caller's deadline."""
