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

import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError
from hammr.perception.ground import Object3D

__all__ = ["seat_height", "stack_points"]

_SPACING = 0.01
"""Spacing (m) of the points that stand for a stack not yet seen (about a depth pixel's
footprint at arm's length, as the measured points around an object are)."""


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


def stack_points(
    destination: Object3D, blocks: Sequence[Object3D], seat: float
) -> NDArray[np.float64]:
    """Points ``(N, 3)`` (base frame, m) on the surface of the stack standing on
    ``destination`` up to ``seat``: the cylinder round the blocks' footprints (the largest half
    diagonal of ``blocks``), its side every ``_SPACING`` and its top. A stack the plan builds is
    not in any image taken before it was built; these points let a grasp beside it keep clear
    of it. Empty when nothing stands on the destination (``seat`` at its top)."""
    base = float(destination.top_z)
    if seat <= base + 1e-6 or not blocks:
        return np.empty((0, 3))
    radius = max(float(np.hypot(b.size[0], b.size[1])) / 2.0 for b in blocks)
    angles = np.linspace(0.0, 2.0 * np.pi, max(8, int(2.0 * np.pi * radius / _SPACING)), False)
    heights = np.linspace(base, seat, max(2, int((seat - base) / _SPACING) + 1))
    ring = np.column_stack([np.cos(angles), np.sin(angles)]) * radius
    side = [np.column_stack([ring, np.full(len(ring), z)]) for z in heights]
    rings = [ring * f for f in np.linspace(0.0, 1.0, max(2, int(radius / _SPACING) + 1))[:-1]]
    top = [np.column_stack([r, np.full(len(r), seat)]) for r in rings]
    pts = np.concatenate([*side, *top])
    pts[:, :2] += np.asarray(destination.position[:2], dtype=float)
    return pts
