"""Block stacking: the symbolic world now; the PyBullet world and its skills later."""

from typing import TYPE_CHECKING, Any

from skills.blocks.symbolic_world import BlocksWorld, block_names, blocks_signature

__all__ = ["BlocksWorld", "block_names", "blocks_signature"]

if TYPE_CHECKING:
    from skills.blocks.pybullet_world import BulletBlocksWorld as BulletBlocksWorld


def __getattr__(name: str) -> Any:
    """Load the PyBullet world on first use so ``import skills.blocks`` stays light.

    PyBullet is slow to import and optional for the symbolic experiments, hence it is
    not in ``__all__`` (a star import would load it).
    """
    if name == "BulletBlocksWorld":
        from skills.blocks.pybullet_world import BulletBlocksWorld

        return BulletBlocksWorld
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
