"""The simulated hand's tool site and the protocol's tool frame, and the wrist's nearest yaw.

The protocol's tool frame (:func:`hammr.tool_frame.tool_frame`) has x = the finger-opening axis
and z = the approach; the MJCF tool site has y = the finger-opening axis and z = the approach
(:func:`tool_rotation`, :func:`site_to_tool`). Rotations are ``(3, 3)`` with columns in the
world frame (the base's axes); angles in radians.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.sim import robot
from hammr.tool_frame import tool_frame

__all__ = ["nearest_yaw", "site_to_tool", "tilt_of", "tool_rotation", "tool_yaw"]


def tool_rotation(yaw: float, approach: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``(3, 3)`` rotation of the TCP *site* for the given yaw and approach (default down).

    Columns are the site's axes in the world/base frame: y is the finger-opening axis (for a
    downward approach ``(cos yaw, sin yaw, 0)``), z the approach, x completes a right-handed
    frame. This is :func:`tool_frame` with its columns arranged as the MJCF site has them.
    """
    frame = tool_frame(yaw, approach)
    return np.column_stack([-frame[:, 1], frame[:, 0], frame[:, 2]])


def site_to_tool(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """The protocol's tool frame (x finger-opening axis, z approach) of a TCP site rotation."""
    r = np.asarray(rotation, dtype=float)
    return np.column_stack([r[:, 1], -r[:, 0], r[:, 2]])


def tool_yaw(rotation: NDArray[np.float64]) -> float:
    """Yaw (rad, in (-pi, pi]) of the finger-opening axis (the site frame's y column) about +z,
    from its horizontal projection."""
    return float(math.atan2(rotation[1, 1], rotation[0, 1]))


def tilt_of(rotation: NDArray[np.float64]) -> float:
    """Angle (rad) between a site rotation's approach (z column) and straight down."""
    return float(math.acos(max(-1.0, min(1.0, -float(rotation[2, 2])))))


def nearest_yaw(target: float, current: float, joint7: float, margin: float = 0.1) -> float:
    """The yaw equivalent to ``target`` modulo pi that is reached by the smallest wrist turn.

    The gripper is symmetric, so ``target`` and ``target + pi`` grasp alike. Of the two, the
    one needing the smaller rotation from ``current`` is taken unless it would drive joint 7
    (currently ``joint7`` rad; a tool yaw increase turns joint 7 the other way) past its
    range, less ``margin``. Returns an angle within pi of ``current`` (not wrapped).
    """
    delta = wrap_angle(target - current)
    candidates = sorted((delta, delta - math.pi, delta + math.pi), key=abs)[:2]
    lo, hi = robot.JOINT_LOWER[6] + margin, robot.JOINT_UPPER[6] - margin
    for d in candidates:
        if lo <= joint7 - d <= hi:
            return current + d
    return current + candidates[0]
