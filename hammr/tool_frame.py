"""The protocol's tool frame: the tool's orientation from its yaw and approach direction.

One home for the convention every backend and the agents share (docs/backends.md): column z is
the **approach** (a unit vector from the wrist towards the fingertips; straight down is
``(0, 0, -1)``), column x the **finger-opening axis**, the horizontal direction
``(cos yaw, sin yaw, 0)`` made perpendicular to the approach, and y = z x x. Frame: the robot
base frame (a backend whose world axes are the base's may pass world vectors). Radians.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["DOWN", "tool_frame"]

DOWN = np.array([0.0, 0.0, -1.0])
"""Straight down, the default approach direction (base axes)."""


def tool_frame(yaw: float, approach: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``(3, 3)`` tool orientation in the protocol's convention (world/base frame columns).

    Column z is ``approach`` (unit, default straight down); column x, the finger-opening
    axis, is the unit vector perpendicular to the approach whose horizontal projection points
    along ``(cos yaw, sin yaw, 0)`` (so :func:`tool_yaw` returns ``yaw``); y = z x x. Raises
    ValueError when the approach is not a unit vector or is horizontal (no such axis).
    """
    a = DOWN if approach is None else np.asarray(approach, dtype=float)
    norm = float(np.linalg.norm(a))
    if a.shape != (3,) or not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
        raise ValueError(f"approach must be a unit 3-vector, got {approach!r}")
    if abs(float(a[2])) < 1e-6:
        raise ValueError("the finger-opening axis is undefined for a horizontal approach")
    d = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = d - float(d @ a) / float(a[2]) * np.array([0.0, 0.0, 1.0])
    x /= float(np.linalg.norm(x))
    return np.column_stack([x, np.cross(a, x), a])
