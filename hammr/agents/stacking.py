"""How high the stack stands that a block is put on: measured, never a block size assumed.

A stack's next block goes onto the top of what already stands on the destination. That top is
measured: the top of the stack as perception last saw it (the destination's top face, or the
blocks found standing on it: :attr:`hammr.agents.perception.SceneEstimate.stack_top`), plus the
measured height (``Object3D.size[2]``) of each block this plan has put there since. The plan's
``stack_clearance`` parameter only adds an extra height per block already stacked (a person's
margin for blocks that settle higher than they measured, :meth:`hammr.plan.Plan.place_height`);
it never stands in for the block size. Heights are z in the robot base frame, metres.
"""

from __future__ import annotations

from collections.abc import Sequence

from hammr.errors import InvalidInputError
from hammr.perception.ground import Object3D

__all__ = ["seat_height"]


def seat_height(
    destination: Object3D, placed: Sequence[Object3D], measured_top: float | None = None
) -> float:
    """z (m) of the top of the stack that the next block is put on.

    Args:
        destination: the located destination (its ``top_z`` is the stack's base).
        placed: the blocks put on it since the stack was last measured, first first (their
            measured heights ``size[2]``, m).
        measured_top: the top of the stack as perception last measured it (z, m), or
            ``None`` when nothing was seen standing on the destination.

    Raises:
        InvalidInputError: a block with no measured height.
    """
    heights = [float(b.size[2]) for b in placed]
    if not all(h > 0.0 for h in heights):
        raise InvalidInputError("A stacked block has no measured height; look at the scene again.")
    base = float(destination.top_z)
    if measured_top is not None and measured_top > base:
        base = float(measured_top)
    return base + sum(heights)
