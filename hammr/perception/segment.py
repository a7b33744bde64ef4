"""Image regions from depth: pixels joined where their 3D points are continuous.

Two neighbouring pixels belong to the same surface when their base-frame points lie within
``max_jump`` metres of each other; a jump larger than that (an occluding edge) separates
regions. Used by the colour detector and to pick an object out of a detector's box.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError

__all__ = ["depth_edges", "label_regions"]


def depth_edges(depth: NDArray[np.floating], max_jump: float = 0.01) -> NDArray[np.bool_]:
    """``(H, W)`` mask of pixels just behind an occluding edge.

    ``depth`` is the ``(H, W)`` camera depth in metres (0 or NaN where invalid). Where two
    neighbours' depths differ by more than ``max_jump`` metres, the farther pixel is marked, so
    the nearer, occluding object keeps its whole outline while the surface behind it parts.
    """
    if depth.ndim != 2:
        raise InvalidInputError("depth must be an (H, W) array in metres.")
    if not max_jump > 0.0:
        raise InvalidInputError("max_jump must be a positive distance in metres.")
    d = depth.astype(np.float32, copy=False)
    if not np.isfinite(d).all():  # NaN as no hit (0); infinities as the largest float32
        d = np.nan_to_num(d, nan=0.0)
    edges = np.zeros(d.shape, dtype=bool)
    lim = np.float32(max_jump)
    dx = d[:, 1:] - d[:, :-1]  # > 0: right pixel farther
    dy = d[1:] - d[:-1]
    edges[:, 1:] |= dx > lim
    edges[:, :-1] |= dx < -lim
    edges[1:] |= dy > lim
    edges[:-1] |= dy < -lim
    return edges


def label_regions(
    mask: NDArray[np.bool_], *, min_pixels: int = 30
) -> tuple[NDArray[np.int32], list[tuple[int, tuple[int, int, int, int]]]]:
    """4-connected regions of ``mask``: ``(labels, kept)``.

    ``labels`` is ``(H, W)`` int32 (0 = background); ``kept`` lists ``(label, box)`` of the
    regions with at least ``min_pixels`` pixels, largest first, ``box = (x0, y0, x1, y1)``
    with exclusive ends.
    """
    if mask.ndim != 2:
        raise InvalidInputError("mask must be a 2-D (H, W) array.")
    m = mask.view(np.uint8) if mask.dtype == np.bool_ else (mask != 0).view(np.uint8)
    labels = np.zeros(m.shape, dtype=np.int32)
    rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
    if rows.size == 0:
        return labels, []
    # label only the box around the mask's pixels: labels in the same raster order
    r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
    n, crop, stats, _ = cv2.connectedComponentsWithStats(
        np.ascontiguousarray(m[r0:r1, c0:c1]), connectivity=4, ltype=cv2.CV_32S
    )
    labels[r0:r1, c0:c1] = crop
    areas = stats[:, cv2.CC_STAT_AREA]
    order = sorted((i for i in range(1, n) if areas[i] >= min_pixels), key=lambda i: -areas[i])
    kept = []
    for i in order:
        x, y, w, h = (int(v) for v in stats[i, :4])
        kept.append((i, (x + c0, y + r0, x + c0 + w, y + r0 + h)))
    return labels, kept
