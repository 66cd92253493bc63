"""Block stacking: the symbolic ``BlocksWorld`` and the PyBullet ``BulletBlocksWorld``.

The PyBullet side (``pybullet_world``, with the Panda in ``arm``, its learned reaching
skill in ``reach``, the controllers and critic costs) is loaded only when
``BulletBlocksWorld`` is first asked for.
"""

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
