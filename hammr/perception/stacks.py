"""Blocks of one colour standing on one another: one cluster of points -> one block per layer.

A colour mask cannot tell a red block on a red block from one tall red box: the two share a
colour and their side faces meet without a jump in depth. Geometry can. Two cues, neither of
which needs a size known in advance:

* **steps in height**: where a block stands off-centre on the one below (or is narrower), the
  lower block's top face shows as a flat level of points below the top, rising above the
  points of the side faces around it (seen from above a horizontal face gathers many points
  at one height, a side face spreads them evenly);
* **proportions**: a block is a cube when its width equals its height, so a layer between two
  levels that is ``n`` times as tall as the top face is wide holds ``n`` cubes.

Everything is in the robot base frame (z up), metres. :func:`split_layers` only says where the
layers lie; :mod:`hammr.perception.ground` locates each layer's points as one block.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from hammr.perception.localize import footprint

__all__ = ["layer_levels", "split_layers"]

FloatArray = NDArray[np.float64]

_BIN = 0.002
"""Height bin (m) of the level histogram: about a depth pixel's noise at arm's length."""
_PEAK = 4.0
"""A flat level holds at least this many times the median points per height bin."""
_LEAST_LAYER = 0.5
"""A layer is at least this share of the top face's width (a thinner step is a chamfer or noise)."""
_ROUNDING = 0.25
"""A layer splits into ``n`` cubes only when its height is within this share of ``n`` widths."""


def _top_width(points: FloatArray, top_z: float) -> float | None:
    """Mean side (m) of the minimum rectangle around the top face's points, if it has enough."""
    top = points[points[:, 2] >= top_z - 2 * _BIN]
    if top.shape[0] < 30:
        return None
    _, sides, _ = footprint(top[:, :2])
    return float(np.mean(sides))


def layer_levels(points: NDArray[np.floating], top_z: float, table_z: float) -> list[float]:
    """Heights (m, ascending, ``top_z`` last) of the top faces of the layers in ``points``.

    ``points (N, 3)`` are one cluster's surface points (base frame); ``top_z`` its top face and
    ``table_z`` the height it stands on. One level (``[top_z]``) means one block.
    """
    p = np.asarray(points, dtype=np.float64)
    p = p[np.all(np.isfinite(p), axis=1)]
    width = _top_width(p, top_z)
    height = top_z - table_z
    if width is None or width <= 0.0 or height < 2.0 * _LEAST_LAYER * width:
        return [top_z]
    least = _LEAST_LAYER * width
    # steps: flat levels of points below the top, well inside the cluster's height
    z = p[:, 2]
    inside = z[(z > table_z + least - _BIN) & (z < top_z - least + _BIN)]
    steps: list[float] = []
    if inside.size >= 30:
        lo = float(inside.min())
        idx = np.floor((inside - lo) / _BIN).astype(np.int64)
        counts = np.bincount(idx)
        # a level rises above the side faces' mean density over the whole height too: for
        # one cube (as tall as wide) the bins well inside it are a band of two or three at
        # mid-height, where one row of a camera's pixels on a side face outnumbers the rest
        span = top_z - table_z - 3 * _BIN
        sides = np.count_nonzero((z > table_z + _BIN) & (z < top_z - 2 * _BIN))
        typical = max(float(np.median(counts[counts > 0])), sides * _BIN / max(span, _BIN), 1.0)
        for k in np.argsort(-counts):
            if counts[k] < max(_PEAK * typical, 20.0):
                break
            level = float(np.median(inside[np.abs(idx - k) <= 1]))
            if all(abs(level - s) >= least for s in steps):
                steps.append(level)
    bounds = [table_z, *sorted(steps), top_z]
    levels: list[float] = []
    for low, high in itertools.pairwise(bounds):
        n = max(1, round((high - low) / width))
        if n > 1 and abs((high - low) - n * width) > _ROUNDING * width:
            n = 1
        levels += [low + (high - low) * (i + 1) / n for i in range(n)]
    return levels


def split_layers(
    points: NDArray[np.floating], top_z: float, table_z: float
) -> list[tuple[FloatArray, float]]:
    """One cluster's points per layer, bottom first: ``[(points (M, 3), layer top z), ...]``.

    A single block comes back whole (``[(points, top_z)]``). A point belongs to the layer whose
    span ``(level below, level]`` holds its height; a layer's top-face points (within one height
    bin under its level) go with it, not with the layer above.
    """
    p = np.asarray(points, dtype=np.float64)
    levels = layer_levels(p, top_z, table_z)
    if len(levels) == 1:
        return [(p, top_z)]
    out: list[tuple[FloatArray, float]] = []
    below = -np.inf
    for i, level in enumerate(levels):
        upper = np.inf if i == len(levels) - 1 else level + _BIN
        chosen = p[(p[:, 2] > below) & (p[:, 2] <= upper)]
        out.append((chosen, level))
        below = upper
    return out
