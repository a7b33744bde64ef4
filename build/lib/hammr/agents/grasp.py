"""Grasp yaw selection from the points around an object (robot base frame, metres, radians).

A two-finger gripper closing on an object from above needs (a) the object to be narrower than
the open fingers along the closing axis, (b) free space where each finger comes down beside it,
and (c) nothing tall under the hand itself. All three are read from the measured surface points
around the object: for each candidate yaw of the finger-opening axis, points that a descending
fingertip or the hand's underside would meet rule that yaw out; among the yaws left, the one
with the most room between the object and the fingers wins. When every yaw is obstructed, the
least obstructed one is returned. Nothing here knows the object's true shape.

The gripper's sizes come from the backend (:class:`hammr.backend.GripperGeometry`), and the
yaws a wrist can take from its ``Capabilities.yaw_range``: a candidate is tried at whichever of
``yaw + k * pi`` lies in the range (a two-finger grasp repeats every pi), or not at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hammr.backend import GripperGeometry

__all__ = [
    "DEFAULT_MARGIN",
    "GraspCheck",
    "best_grasp",
    "candidate_yaws",
    "check_grasp",
    "choose_grasp_yaw",
    "fit_yaw",
    "footprint_extent",
    "nearest_yaw_in_range",
    "reach",
    "wrap_half_pi",
]

DEFAULT_MARGIN = 0.003
"""Clearance required around fingers and hand, m."""


@dataclass(frozen=True)
class GraspCheck:
    """How a top-down grasp at one yaw fares against the measured points.

    Attributes:
        yaw: the finger-opening axis's yaw, rad.
        obstructions: points a descending fingertip or the hand's underside would meet.
        room: least gap between the object's points and an open finger's inner face, m
            (the opening's half when no points lie between the fingers).
    """

    yaw: float
    obstructions: int
    room: float


def reach(gripper: GripperGeometry, margin: float = DEFAULT_MARGIN) -> float:
    """Horizontal distance from the tool centre within which points matter, m."""
    return float(np.hypot(gripper.hand_half_length, gripper.hand_half_width)) + margin


def wrap_half_pi(angle: float) -> float:
    """Angle wrapped to ``[-pi/2, pi/2)``: a two-finger grasp repeats every pi."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def fit_yaw(yaw: float, yaw_range: tuple[float, float] | None) -> float | None:
    """``yaw`` turned by a multiple of pi into ``yaw_range`` (the same grasp), or ``None`` when
    no such turn lands in it (or the wrist has no yaw, ``yaw_range`` ``None``).

    Of several that fit, the one nearest ``yaw`` itself.
    """
    if yaw_range is None:
        return None
    low, high = float(yaw_range[0]), float(yaw_range[1])
    k_low, k_high = math.ceil((low - yaw) / math.pi - 1e-12), math.floor((high - yaw) / math.pi)
    if k_low > k_high:
        return None
    k = min(range(k_low, k_high + 1), key=abs)
    return float(yaw + k * math.pi)


def nearest_yaw_in_range(yaw: float, yaw_range: tuple[float, float]) -> float:
    """``yaw`` fitted into ``yaw_range`` (:func:`fit_yaw`), else the end of the range whose
    finger axis is nearest ``yaw``'s (rad)."""
    fitted = fit_yaw(yaw, yaw_range)
    if fitted is not None:
        return fitted
    ends = (float(yaw_range[0]), float(yaw_range[1]))
    return min(ends, key=lambda end: abs(wrap_half_pi(end - yaw)))


def candidate_yaws(yaw_range: tuple[float, float], step: float = math.radians(5.0)) -> list[float]:
    """Yaws (rad, each within ``yaw_range``) covering every finger axis the range allows,
    about ``step`` apart."""
    fitted = (fit_yaw(c, yaw_range) for c in _pad_axis_yaws(yaw_range, step))
    return [y for y in fitted if y is not None]


def _pad_axis_yaws(yaw_range: tuple[float, float], step: float) -> list[float]:
    """Candidate yaws covering every finger axis the range allows (rad, each in the range)."""
    low, high = float(yaw_range[0]), float(yaw_range[1])
    if high - low >= math.pi:
        return [float(y) for y in np.arange(-math.pi / 2, math.pi / 2, step)]
    count = max(1, math.ceil((high - low) / step))
    return [float(y) for y in np.linspace(low, high, count + 1)]


def footprint_extent(size: NDArray[np.float64], object_yaw: float | None, yaw: float) -> float:
    """Extent (m) along the finger-opening axis at ``yaw`` of a box footprint ``size[:2]``
    turned by ``object_yaw`` (a round object, ``object_yaw`` ``None``: its larger side)."""
    sx, sy = float(size[0]), float(size[1])
    if object_yaw is None:
        return max(sx, sy)
    d = yaw - object_yaw
    return abs(math.cos(d)) * sx + abs(math.sin(d)) * sy


def check_grasp(
    points: NDArray[np.float64],
    centre: NDArray[np.float64],
    grasp_z: float,
    yaw: float,
    gripper: GripperGeometry,
    *,
    margin: float = DEFAULT_MARGIN,
) -> GraspCheck:
    """Obstructions and room of a top-down grasp at ``yaw`` (see the module docstring).

    Args:
        points: ``(N, 3)`` finite surface points around the object (base frame, m).
        centre: ``(2,)`` or ``(3,)`` grasp centre; only x and y are used.
        grasp_z: height of the tool centre point at the grasp, m.
        yaw: the finger-opening axis's yaw, rad.
        gripper: the gripper's geometry.
        margin: clearance required around fingers and hand, m.
    """
    g = gripper
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    xy = pts[:, :2] - np.asarray(centre, dtype=float)[:2]
    finger_hits = pts[:, 2] > grasp_z - g.tip_offset + margin  # a fingertip would meet them
    hand_hits = pts[:, 2] > grasp_z + g.hand_clearance - margin  # the hand would meet them
    inner = g.max_opening / 2.0
    outer = inner + g.finger_depth + margin
    half_width = g.finger_width / 2.0 + margin
    u = xy @ np.array([math.cos(yaw), math.sin(yaw)])
    v = xy @ np.array([-math.sin(yaw), math.cos(yaw)])
    au, av = np.abs(u), np.abs(v)
    band = finger_hits & (av < half_width)
    landing = band & (au >= inner - margin) & (au <= outer)
    under_hand = hand_hits & (au < g.hand_half_length + margin) & (av < g.hand_half_width + margin)
    obstructions = int(np.count_nonzero(landing) + np.count_nonzero(under_hand))
    between = au[band & (au < inner - margin)]
    room = inner - (float(between.max()) if len(between) else 0.0)
    return GraspCheck(float(yaw), obstructions, room)


def choose_grasp_yaw(
    points: NDArray[np.float64],
    centre: NDArray[np.float64],
    grasp_z: float,
    *,
    gripper: GripperGeometry,
    preferred: float | None = None,
    yaw_range: tuple[float, float] = (-math.pi, math.pi),
    margin: float = DEFAULT_MARGIN,
    step: float = math.radians(5.0),
) -> float | None:
    """The yaw of the finger-opening axis (rad, within ``yaw_range``) for a top-down grasp:
    :func:`best_grasp`'s yaw, or ``None`` when there are too few points to judge."""
    best = best_grasp(
        points,
        centre,
        grasp_z,
        gripper=gripper,
        preferred=preferred,
        yaw_range=yaw_range,
        margin=margin,
        step=step,
    )
    return None if best is None else best.yaw


def best_grasp(
    points: NDArray[np.float64],
    centre: NDArray[np.float64],
    grasp_z: float,
    *,
    gripper: GripperGeometry,
    preferred: float | None = None,
    yaw_range: tuple[float, float] = (-math.pi, math.pi),
    margin: float = DEFAULT_MARGIN,
    step: float = math.radians(5.0),
) -> GraspCheck | None:
    """The best top-down grasp among the yaws ``yaw_range`` allows (fewest obstructions, then
    the most room), with its check.

    Args:
        points: ``(N, 3)`` surface points around the object (base frame, m), table excluded.
        centre: ``(2,)`` or ``(3,)`` grasp centre; only x and y are used.
        grasp_z: height of the tool centre point at the grasp, m.
        gripper: the gripper's geometry (from the backend).
        preferred: a yaw to favour among equally good ones (e.g. the current tool yaw).
        yaw_range: the yaws the wrist can take, rad (``Capabilities.yaw_range``).
        margin: clearance required around fingers and hand, m.
        step: spacing of the candidate yaws, rad.

    Returns:
        The best grasp, or ``None`` when there are too few points to judge.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < 10:
        return None
    best: tuple[tuple[int, float], GraspCheck] | None = None
    for yaw in candidate_yaws(yaw_range, step):
        check = check_grasp(pts, centre, grasp_z, yaw, gripper, margin=margin)
        room = check.room
        room -= 0.0 if preferred is None else 1e-3 * abs(wrap_half_pi(yaw - preferred))
        key = (-check.obstructions, room)
        if best is None or key > best[0]:
            best = (key, check)
    return None if best is None else best[1]
