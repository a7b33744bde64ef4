"""The supporting surface: the table-top height and what stands above it.

Heights are base-frame z in metres. The table is the dominant horizontal surface in view: the
mode of the valid points' heights. Objects are the points that stand clear of it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.errors import PerceptionError

__all__ = ["estimate_table_height", "height_above_table"]


def estimate_table_height(observation: Observation, *, bin_size: float = 0.002) -> float:
    """Base-frame height (m) of the table top seen in ``observation``.

    The histogram mode of the valid points' z (``bin_size`` metres wide), refined to the median
    of the points in the modal bin and its neighbours. Raises :class:`PerceptionError` when the
    frame has too few valid points to tell.
    """
    pts = observation.points
    step = 4  # every 4th row and column is plenty for a mode
    z = pts[::step, ::step, 2].ravel()
    z = z[np.isfinite(z)]
    if z.size < 100:
        raise PerceptionError(
            f"Camera {observation.camera!r} sees too few valid points to find the table."
        )
    lo, hi = float(z.min()), float(z.max())
    nbins = max(1, int(np.ceil((hi - lo) / bin_size)))
    hist, edges = np.histogram(z, bins=nbins, range=(lo, lo + nbins * bin_size))
    k = int(np.argmax(hist))
    near = z[(z >= edges[max(k - 1, 0)]) & (z <= edges[min(k + 2, nbins)])]
    return float(np.median(near))


def height_above_table(observation: Observation, table_z: float) -> NDArray[np.float64]:
    """``(H, W)`` height of every pixel's point above the table (m); NaN where invalid."""
    return np.asarray(observation.points[..., 2], dtype=np.float64) - table_z
