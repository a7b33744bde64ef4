"""The supporting surface's height: the table top, from the robust plane fit.

Heights are base-frame z in metres. See :mod:`hammr.perception.plane` for how the plane is
found (RANSAC over the workspace region, never the floor far below).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.perception.plane import fit_support_plane

__all__ = ["estimate_table_height", "height_above_table"]


def estimate_table_height(observation: Observation) -> float:
    """Base-frame height (m) of the support plane under the base origin.

    Raises :class:`~hammr.errors.PerceptionError` when the frame shows too little of it.
    """
    return fit_support_plane(observation, exclude=observation.robot_mask).z


def height_above_table(observation: Observation, table_z: float) -> NDArray[np.float64]:
    """``(H, W)`` height of every pixel's point above the table (m); NaN where invalid."""
    return np.asarray(observation.points[..., 2], dtype=np.float64) - table_z
