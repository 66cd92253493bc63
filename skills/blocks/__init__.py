"""Block stacking: the symbolic world now; the PyBullet world and its skills later."""

from skills.blocks.symbolic import BlocksWorld, block_names, blocks_signature

__all__ = ["BlocksWorld", "block_names", "blocks_signature"]
