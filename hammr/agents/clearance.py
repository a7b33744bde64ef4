"""Paths that keep clear of the other objects (robot base frame, metres).

A free move of the tool (an approach, a carry) runs in straight lines between waypoints. What
it must keep clear of is given as measured **obstacle points**: the surface points perception
kept around the objects, and the footprints of the other located objects (their measured
size and yaw, sampled up to their tops). The moving body reaches ``hang`` below the tool
centre point (the fingertips, or the underside of a held object) and ``radius`` sideways from
it (the hand, or the held object). A segment is clear when no obstacle point within
``radius + clearance`` of its horizontal path stands higher than ``clearance`` below the
body's underside there. :func:`clear_route` keeps the straight line when it is clear, and
otherwise rises first to the height that clears every point on the way, crosses level and
comes down. Points inside the moving body where it starts are its own (or what it holds) and
are left out. Nothing here knows an object's true shape.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

__all__ = ["CLEARANCE", "box_points", "clear_route", "in_the_way", "safe_height"]

CLEARANCE = 0.02
"""Gap kept between the hand (or the held object) and any other object, m."""
_SAMPLE = 0.01
"""Spacing of the samples along a path and over a footprint, m."""


def box_points(
    centre: Iterable[float], size: Iterable[float], yaw: float | None, top: float
) -> NDArray[np.float64]:
    """``(N, 3)`` points covering a footprint (centre ``(x, y, ...)``, full ``size`` ``(sx,
    sy, ...)`` along its own axes, turned by ``yaw`` rad, ``None`` = 0) at height ``top``."""
    c = np.asarray(list(centre), dtype=float)[:2]
    s = np.asarray(list(size), dtype=float)[:2]
    nu = max(2, math.ceil(float(s[0]) / _SAMPLE) + 1)
    nv = max(2, math.ceil(float(s[1]) / _SAMPLE) + 1)
    u, v = np.meshgrid(np.linspace(-s[0] / 2, s[0] / 2, nu), np.linspace(-s[1] / 2, s[1] / 2, nv))
    a = 0.0 if yaw is None else float(yaw)
    x = c[0] + math.cos(a) * u - math.sin(a) * v
    y = c[1] + math.sin(a) * u + math.cos(a) * v
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, float(top))])


def _samples(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    n = max(2, math.ceil(float(np.linalg.norm(b - a)) / _SAMPLE) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a + t * (b - a), dtype=float)


def _near(
    path: NDArray[np.float64], points: NDArray[np.float64], reach: float
) -> NDArray[np.bool_]:
    """``(M, N)``: path sample i is within ``reach`` horizontally of point j."""
    d = path[:, None, :2] - points[None, :, :2]
    return np.asarray(np.einsum("ijk,ijk->ij", d, d) <= reach * reach)


def _clean(points: NDArray[np.float64]) -> NDArray[np.float64]:
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts[np.all(np.isfinite(pts), axis=1)]


def _passing(
    a: NDArray[np.float64], b: NDArray[np.float64], points: NDArray[np.float64], reach: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """The finite obstacle points ``(N, 3)``, the samples of the path ``a -> b`` ``(M, 3)`` and
    which points each sample passes within ``reach`` horizontally ``(M, N)`` (m)."""
    pts = _clean(points)
    path = _samples(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return pts, path, _near(path, pts, reach)


def _outside_body(
    at: NDArray[np.float64], points: NDArray[np.float64], *, hang: float, radius: float
) -> NDArray[np.float64]:
    """The points not inside the moving body where it stands now (within ``radius`` of the tool
    horizontally and above its underside): those are the body itself (the hand's own points a
    robot mask missed), or something it already holds or touches."""
    pts = _clean(points)
    d = pts[:, :2] - np.asarray(at, dtype=float)[:2]
    inside = (np.einsum("ij,ij->i", d, d) <= radius * radius) & (pts[:, 2] > at[2] - hang)
    return np.asarray(pts[~inside])


def in_the_way(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    points: NDArray[np.float64],
    *,
    hang: float,
    radius: float,
    clearance: float = CLEARANCE,
) -> int:
    """How many obstacle points the straight tool path ``a -> b`` (``(3,)`` each, m) comes too
    close to (0: the path is clear)."""
    pts, path, near = _passing(a, b, points, radius + clearance)
    low = pts[None, :, 2] > path[:, None, 2] - hang - clearance
    return int(np.count_nonzero(np.any(near & low, axis=0)))


def safe_height(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    points: NDArray[np.float64],
    *,
    hang: float,
    radius: float,
    clearance: float = CLEARANCE,
) -> float:
    """The lowest tool height (m) at which a level move over the horizontal path ``a -> b``
    keeps ``clearance`` above every obstacle point it passes (``-inf`` when it passes none)."""
    pts, _, near = _passing(a, b, points, radius + clearance)
    passed = np.any(near, axis=0)
    if not np.any(passed):
        return -math.inf
    return float(pts[passed, 2].max()) + clearance + hang


def clear_route(
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    points: NDArray[np.float64],
    *,
    hang: float,
    radius: float,
    clearance: float = CLEARANCE,
) -> tuple[list[NDArray[np.float64]], float | None]:
    """Waypoints (ending at ``goal``) of a tool path from ``start`` that keeps clear, and the
    height it had to rise to (``None`` when the straight line was clear).

    The detour rises at ``start`` to the safe height over the whole horizontal path (when
    ``start`` is lower), crosses to above ``goal`` at that height, and comes straight down;
    every point of it is at least that high until the last, vertical leg.
    """
    a = np.asarray(start, dtype=float)
    b = np.asarray(goal, dtype=float)
    kwargs = {"hang": hang, "radius": radius, "clearance": clearance}
    points = _outside_body(a, points, hang=hang, radius=radius)
    if not in_the_way(a, b, points, **kwargs):
        return [b], None
    level = max(safe_height(a, b, points, **kwargs), float(b[2]))
    route = [np.array([b[0], b[1], level]), b]
    if float(a[2]) < level:  # rise first; from higher up, come down towards the goal
        route.insert(0, np.array([a[0], a[1], level]))
    route = [p for i, p in enumerate(route) if i == len(route) - 1 or not np.allclose(p, b)]
    return route, level
