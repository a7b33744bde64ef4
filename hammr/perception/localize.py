"""From an object's points to its pose: outliers, centre, top face, yaw and size.

All inputs and outputs are in the robot base frame (x forward, y left, z up), metres and
radians. Cameras see only an object's visible surface; the estimates below correct for that:

* resting objects (on the table): the footprint (the minimum-area rectangle of the points'
  x, y; every point of a prism lies inside it) gives the x, y centre and the yaw; the top face
  height ``top_z`` and the table height give the z centre ``(top_z + table_z) / 2``;
* round floating objects (spheres, the lift zone): a least-squares sphere fit to the visible
  cap gives the centre and radius;
* cubes not on the table (on another block): ``z = top_z - edge / 2``;
* buttons: the centre of the base, whose top is the lower of the two flat levels (the cap
  stands on it); ``top_z`` is the cap's top.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.errors import InvalidInputError, PerceptionError

__all__ = [
    "ROUND_KINDS",
    "Pose",
    "estimate_pose",
    "fit_sphere",
    "footprint",
    "mode_height",
    "reject_outliers",
]

FloatArray = NDArray[np.float64]

ROUND_KINDS: frozenset[str] = frozenset({"sphere", "zone", "tomato"})
"""Kinds with no meaningful yaw."""

_FLOATING_KINDS = frozenset({"sphere", "zone"})


@dataclass(frozen=True, eq=False)
class Pose:
    """Geometry of one object estimated from its points (base frame, metres, radians).

    Attributes:
        position: ``(3,)`` centre of the object's bounding box.
        top_z: height of its top face (or top point).
        yaw: rotation about +z of its footprint's first side from +x, in ``[-pi/2, pi/2)``
            (``[-pi/4, pi/4)`` for cubes, whose yaw repeats every quarter turn); ``None`` for
            round objects.
        size: ``(3,)`` extents along its own x, y (footprint sides) and z.
        num_points: how many points were used after outlier rejection.
        residual: root-mean-square distance (m) of the points from the fitted shape; 0 for
            footprints.
    """

    position: FloatArray
    top_z: float
    yaw: float | None
    size: FloatArray
    num_points: int
    residual: float = 0.0


def _check_points(points: NDArray[np.floating]) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError("points must be an (N, 3) array in metres.")
    return p[np.all(np.isfinite(p), axis=1)]


def reject_outliers(
    points: NDArray[np.floating], *, k: float = 3.0, floor: float = 0.02
) -> FloatArray:
    """Drop points far from the rest (stray pixels of another surface).

    A point is kept when its distance to the median point is at most
    ``max(k * median distance, floor)`` metres. The distance is 3D, so flat distributions (one
    face seen edge-on) keep their extent. NaN rows are dropped.
    """
    p = _check_points(points)
    if p.shape[0] < 3:
        return p
    dist = np.linalg.norm(p - np.median(p, axis=0), axis=1)
    lim = max(k * float(np.median(dist)), floor)
    return p[dist <= lim]


def fit_sphere(points: NDArray[np.floating]) -> tuple[FloatArray, float, float]:
    """Least-squares sphere through ``points (N, 3)``: ``(centre, radius, rms residual)``.

    Raises :class:`PerceptionError` with fewer than 10 points or a degenerate fit.
    """
    p = _check_points(points)
    if p.shape[0] < 10:
        raise PerceptionError("A sphere fit needs at least 10 surface points.")
    mean = p.mean(axis=0)
    q = p - mean  # centred for conditioning
    A = np.column_stack([2.0 * q, np.ones(q.shape[0])])
    b = np.sum(q * q, axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = sol[:3]
    r2 = sol[3] + c @ c
    if not np.isfinite(r2) or r2 <= 0.0:
        raise PerceptionError("The points do not fit a sphere.")
    r = float(np.sqrt(r2))
    res = float(np.sqrt(np.mean((np.linalg.norm(q - c, axis=1) - r) ** 2)))
    return c + mean, r, res


def footprint(xy: NDArray[np.floating]) -> tuple[FloatArray, FloatArray, float]:
    """Minimum-area rectangle of points ``xy (N, 2)``: ``(centre (2,), sides (2,), yaw)``.

    ``yaw`` is the direction of the first side from +x, wrapped to ``[-pi/2, pi/2)``;
    ``sides[0]`` is the length along it.
    """
    arr = np.asarray(xy, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 3:
        raise InvalidInputError("footprint needs an (N, 2) array with N >= 3.")
    # millimetres keep cv2's float32 arithmetic well away from rounding
    rect = cv2.minAreaRect(np.ascontiguousarray(arr * 1000.0, dtype=np.float32))
    corners = cv2.boxPoints(rect).astype(np.float64) / 1000.0
    e0 = corners[1] - corners[0]
    e1 = corners[2] - corners[1]
    centre = corners.mean(axis=0)
    sides = np.array([np.linalg.norm(e0), np.linalg.norm(e1)])
    yaw = float(np.arctan2(e0[1], e0[0]))
    yaw = wrap_angle(yaw, np.pi)
    return centre, sides, yaw


def _top_z(z: FloatArray) -> float:
    hi = float(np.percentile(z, 99.0))
    top = z[z >= hi - 0.004]
    return float(np.median(top))


def mode_height(z: FloatArray, bin_size: float = 0.002) -> float:
    """The most common of heights ``z`` (a flat face seen from above), refined by a median."""
    lo = float(z.min())
    idx = np.floor((z - lo) / bin_size).astype(np.int64)
    k = int(np.argmax(np.bincount(idx)))
    return float(np.median(z[np.abs(idx - k) <= 1]))


def estimate_pose(points: NDArray[np.floating], kind: str | None, table_z: float) -> Pose:
    """Centre, top height, yaw and size of an object of ``kind`` from its surface points.

    ``points`` are base-frame points of one object (any cameras); ``table_z`` the table-top
    height. ``kind`` selects the shape model (see the module docstring); ``None`` treats the
    object as a resting prism. Raises :class:`PerceptionError` with too few points.
    """
    p = reject_outliers(points)
    if p.shape[0] < 10:
        raise PerceptionError(f"Too few points ({p.shape[0]}) to locate the object.")
    z = p[:, 2]
    top_z = _top_z(z)
    if kind in _FLOATING_KINDS:
        centre, r, res = fit_sphere(p)
        extent = float(np.max(np.ptp(p, axis=0)))
        if r > max(extent, 0.01) * 1.5 or r < 0.003:
            # a nearly flat cap is ill-conditioned: fall back to the visible cap's extent
            r = extent / 2.0
            centre = np.array([*np.median(p[:, :2], axis=0), top_z - r])
        return Pose(centre, float(centre[2] + r), None, np.full(3, 2.0 * r), p.shape[0], res)
    if kind == "tomato":
        try:
            centre, r, res = fit_sphere(p)
            ok = 0.01 < r < 0.1
        except PerceptionError:
            ok = False
        if ok:
            xy = centre[:2]
        else:
            xy, _, _ = footprint(p[:, :2])
            res = 0.0
        height = top_z - table_z
        width = float(np.max(np.ptp(p[:, :2], axis=0)))
        pos = np.array([xy[0], xy[1], table_z + height / 2.0])
        return Pose(pos, top_z, None, np.array([width, width, height]), p.shape[0], res)
    # prisms: footprint from every point (side faces lie on the footprint's outline); the top
    # face is the most common height near the top, which noise in depth does not push upwards
    hi = float(np.percentile(z, 99.0))
    top_z = mode_height(z[z >= hi - 0.008])
    xy, sides, yaw = footprint(p[:, :2])
    if kind in ("cube", "bin"):
        # a whole top face outlines the footprint too, and depth noise widens it evenly on
        # every side, where seen side faces widen it only towards the camera
        top = p[z >= top_z - 0.004]
        if top.shape[0] >= 30:
            xy_t, sides_t, yaw_t = footprint(top[:, :2])
            if float(sides_t.min()) >= 0.8 * float(sides.min()):
                xy, sides, yaw = xy_t, sides_t, yaw_t
    height = top_z - table_z
    if kind == "cube":
        yaw = wrap_angle(yaw, np.pi / 2)
        edge = float(np.mean(sides))
        if height > 1.5 * edge:  # on top of something: trust the top face and the edge
            zc = top_z - edge / 2.0
            height = edge
        else:
            zc = table_z + height / 2.0
    elif kind == "button":
        # the base's centre: half the height of its top face, the lower of the two levels
        low = z[z < top_z - 0.006]
        base_top = mode_height(low) if low.size >= 10 else top_z
        zc = table_z + max(base_top - table_z, 0.0) / 2.0
    else:
        zc = table_z + max(height, 0.0) / 2.0
    pos = np.array([xy[0], xy[1], zc])
    size = np.array([sides[0], sides[1], max(height, 0.0)])
    return Pose(pos, top_z, yaw, size, p.shape[0])
