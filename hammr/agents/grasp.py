"""Grasp yaw selection from the points around an object (robot base frame, metres, radians).

A two-finger gripper closing on an object from above needs (a) the object to be narrower than
the open fingers along the closing axis, (b) free space where each finger comes down beside it,
and (c) nothing tall under the hand itself. All three are read from the measured surface points
around the object: for each candidate yaw of the finger-opening axis, points that a descending
fingertip or the hand's underside would meet rule that yaw out; among the yaws left, the one
with the most room between the object and the fingers wins. When every yaw is obstructed, the
least obstructed one is returned. Nothing here knows the object's true shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["GripperGeometry", "choose_grasp_yaw", "wrap_half_pi"]


@dataclass(frozen=True)
class GripperGeometry:
    """The gripper as seen from above, metres (defaults: the simulated Panda hand).

    Attributes:
        max_opening: gap between the pads when fully open.
        width: finger extent across the closing axis.
        thickness: finger extent along the closing axis.
        tip_offset: how far the fingertips reach below the tool centre point.
        hand_half_length: half the hand's extent along the closing axis.
        hand_half_width: half the hand's extent across it.
        hand_clearance: height of the hand's underside above the tool centre point.
        margin: clearance required around fingers and hand.
    """

    max_opening: float = 0.08
    width: float = 0.021
    thickness: float = 0.020
    tip_offset: float = 0.009
    hand_half_length: float = 0.095
    hand_half_width: float = 0.025
    hand_clearance: float = 0.045
    margin: float = 0.003

    @property
    def reach(self) -> float:
        """Horizontal distance from the tool centre within which points matter, m."""
        return float(np.hypot(self.hand_half_length, self.hand_half_width)) + self.margin


def choose_grasp_yaw(
    points: NDArray[np.float64],
    centre: NDArray[np.float64],
    grasp_z: float,
    *,
    gripper: GripperGeometry | None = None,
    preferred: float | None = None,
    step: float = math.radians(5.0),
) -> float | None:
    """The yaw of the finger-opening axis (rad, in ``[-pi/2, pi/2)``) for a top-down grasp.

    Args:
        points: ``(N, 3)`` surface points around the object (base frame, m), table excluded.
        centre: ``(2,)`` or ``(3,)`` grasp centre; only x and y are used.
        grasp_z: height of the tool centre point at the grasp, m.
        gripper: gripper geometry (defaults fit the simulated Panda hand).
        preferred: a yaw to favour among equally good ones (e.g. the current tool yaw).
        step: spacing of the candidate yaws, rad.

    Returns:
        The best yaw, or ``None`` when there are too few points to judge.
    """
    g = gripper or GripperGeometry()
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < 10:
        return None
    xy = pts[:, :2] - np.asarray(centre, dtype=float)[:2]
    finger_hits = pts[:, 2] > grasp_z - g.tip_offset + g.margin  # a fingertip would meet them
    hand_hits = pts[:, 2] > grasp_z + g.hand_clearance - g.margin  # the hand would meet them
    inner = g.max_opening / 2.0
    outer = inner + g.thickness + g.margin
    half_width = g.width / 2.0 + g.margin
    best: tuple[int, float, float] | None = None  # (-obstructions, room, yaw)
    for yaw in np.arange(-math.pi / 2, math.pi / 2, step):
        u = xy @ np.array([math.cos(yaw), math.sin(yaw)])
        v = xy @ np.array([-math.sin(yaw), math.cos(yaw)])
        au, av = np.abs(u), np.abs(v)
        band = finger_hits & (av < half_width)
        landing = band & (au >= inner - g.margin) & (au <= outer)
        under_hand = (
            hand_hits & (au < g.hand_half_length + g.margin) & (av < g.hand_half_width + g.margin)
        )
        obstructions = int(np.count_nonzero(landing) + np.count_nonzero(under_hand))
        between = au[band & (au < inner - g.margin)]
        room = inner - (float(between.max()) if len(between) else 0.0)
        room -= 0.0 if preferred is None else 1e-3 * abs(wrap_half_pi(float(yaw) - preferred))
        key = (-obstructions, room, float(yaw))
        if best is None or key[:2] > best[:2]:
            best = key
    return None if best is None else best[2]


def wrap_half_pi(angle: float) -> float:
    """Angle wrapped to ``[-pi/2, pi/2)``: a two-finger grasp repeats every pi."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2
