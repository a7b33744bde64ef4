"""The support plane: the surface objects stand on, fitted robustly in the robot's workspace.

Base frame (x forward, y left, z up), metres. The plane is found by RANSAC over the points a
camera sees inside the **workspace region** (:class:`Workspace`: within the arm's reach of the
base axis and near the base's height), never over the whole view: a wide camera also sees the
floor far below the table, walls and the robot. Points are thinned to one per 1 cm voxel first,
so each surface counts by its area, not by how close it is to the camera; the plane with the
largest area among nearly horizontal candidates wins, and is refined by least squares on its
inliers. Its residual spread measures the depth noise, which sets every later threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.framecache import array_key, memo

__all__ = ["SupportPlane", "Workspace", "fit_support_plane"]

FloatArray = NDArray[np.float64]

_BLOCK = 16384  # rows per block when measuring heights of many points
_COUNT_BLOCK = 1 << 17  # point-plane distances per band when counting RANSAC inliers


@dataclass(frozen=True)
class Workspace:
    """Where a support surface may lie, relative to the robot base (metres, base frame).

    Attributes:
        min_radius, max_radius: horizontal distance from the base's z axis; the defaults
            cover what an arm of about a metre reaches, leaving out its own base.
        min_z, max_z: heights relative to the base (a robot stands on or near its table; a
            floor 0.75 m below a table top lies outside).
        max_tilt: largest angle (rad) between the plane's normal and base +z.
    """

    min_radius: float = 0.12
    max_radius: float = 1.2
    min_z: float = -0.5
    max_z: float = 0.5
    max_tilt: float = float(np.radians(12.0))

    def __post_init__(self) -> None:
        if not (0.0 <= self.min_radius < self.max_radius and self.min_z < self.max_z):
            raise InvalidInputError("A Workspace needs min_radius < max_radius, min_z < max_z.")
        if not 0.0 < self.max_tilt < np.pi / 2:
            raise InvalidInputError("Workspace.max_tilt must lie in (0, pi/2) radians.")

    def contains(self, points: FloatArray) -> NDArray[np.bool_]:
        """``(N,)`` which of ``points (N, 3)`` lie in the region (False for NaN rows)."""
        r = np.hypot(points[:, 0], points[:, 1])
        z = points[:, 2]
        with np.errstate(invalid="ignore"):
            return np.asarray(
                (r >= self.min_radius)
                & (r <= self.max_radius)
                & (z >= self.min_z)
                & (z <= self.max_z)
            )


@dataclass(frozen=True)
class SupportPlane:
    """A plane ``normal . p + offset = 0`` in the base frame, ``normal`` pointing up.

    Attributes:
        normal: ``(3,)`` unit normal, ``normal[2] > 0``.
        offset: metres.
        noise: robust standard deviation (m) of the inliers' distances to the plane: the
            depth noise as this camera sees the surface (0 for exact depth).
        area: how much of the surface was seen, m^2 (1 cm voxels).
    """

    normal: FloatArray
    offset: float
    noise: float
    area: float

    def height(self, points: NDArray[np.floating]) -> FloatArray:
        """Signed distance (m) of ``points (..., 3)`` above the plane; NaN stays NaN."""
        pts = np.asarray(points)
        if pts.ndim < 2:
            h = np.asarray(np.asarray(pts, dtype=np.float64) @ self.normal, dtype=np.float64)
        else:  # in blocks of rows that stay in cache, each row as in one product
            flat = pts.reshape(-1, 3)
            h = np.empty(flat.shape[0], dtype=np.float64)
            for i in range(0, flat.shape[0], _BLOCK):
                block = np.asarray(flat[i : i + _BLOCK], dtype=np.float64)
                np.matmul(block, self.normal, out=h[i : i + _BLOCK])
            h = h.reshape(pts.shape[:-1])
        h += self.offset
        return h

    def z_at(self, x: float, y: float) -> float:
        """Base-frame height of the plane under ``(x, y)``, metres."""
        n = self.normal
        return float(-(self.offset + n[0] * x + n[1] * y) / n[2])

    @property
    def z(self) -> float:
        """The plane's height under the base origin, metres (the table height)."""
        return self.z_at(0.0, 0.0)


_VOXEL = 0.01
_INLIER = 0.008  # m: RANSAC inlier band (wide enough for a few mm of depth noise)


def _voxel_thin(points: FloatArray) -> FloatArray:
    """The first of ``points (N, 3)`` in each 1 cm voxel, in the voxels' key order."""
    keys = np.floor(points / _VOXEL).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    # a point in the voxel of the point before it is not its voxel's first: sort without it
    lead = np.empty(flat.shape[0], dtype=bool)
    lead[:1] = True
    np.not_equal(flat[1:], flat[:-1], out=lead[1:])
    runs = np.flatnonzero(lead)
    _, first = np.unique(flat[runs], return_index=True)
    return points[runs[first]]


def _inlier_counts(
    points: FloatArray, normals: FloatArray, offsets: FloatArray
) -> NDArray[np.int64]:
    """``(K,)`` how many of ``points (N, 3)`` lie within ``_INLIER`` of each plane
    ``normals[k] . p + offsets[k] = 0``; a band of points at a time, so that the distances
    (each the one dot product of the whole ``points @ normals.T``) stay in cache."""
    counts = np.zeros(normals.shape[0], dtype=np.int64)
    rows = max(1, min(_COUNT_BLOCK // max(normals.shape[0], 1), np.iinfo(np.uint16).max))
    dist = np.empty((min(rows, points.shape[0]), normals.shape[0]))
    near = np.empty(dist.shape, dtype=bool)
    across = normals.T
    for i in range(0, points.shape[0], rows):
        band = points[i : i + rows]
        d, m = dist[: band.shape[0]], near[: band.shape[0]]
        np.matmul(band, across, out=d)
        d += offsets
        np.abs(d, out=d)
        np.less(d, _INLIER, out=m)
        counts += m.view(np.uint8).sum(axis=0, dtype=np.uint16)  # a band's count fits 16 bits
    return counts


def fit_support_plane(
    observation: Observation,
    *,
    workspace: Workspace | None = None,
    exclude: NDArray[np.bool_] | None = None,
    iterations: int = 200,
    seed: int = 0,
) -> SupportPlane:
    """The support plane seen in ``observation`` (see the module docstring).

    ``exclude`` is an ``(H, W)`` mask of pixels to leave out (the robot). Deterministic for a
    given ``seed``; fitted once per observation and arguments (:mod:`hammr.perception.framecache`).
    Raises :class:`PerceptionError` when too little of a nearly horizontal surface lies in the
    workspace region.
    """
    ws = workspace or Workspace()
    if exclude is not None and exclude.shape != observation.points.shape[:2]:
        raise InvalidInputError("exclude must be an (H, W) mask like the image.")
    key = ("support_plane", ws, array_key(exclude), int(iterations), int(seed))
    return memo(observation, key, lambda: _fit(observation, ws, exclude, iterations, seed))


def _fit(
    observation: Observation,
    ws: Workspace,
    exclude: NDArray[np.bool_] | None,
    iterations: int,
    seed: int,
) -> SupportPlane:
    step = 3  # every third row and column
    pts = observation.points[::step, ::step]
    keep = np.isfinite(pts[..., 2])
    if exclude is not None:
        keep &= ~exclude[::step, ::step]
    sub = pts[keep].astype(np.float64)
    sub = sub[ws.contains(sub)]
    if sub.shape[0] < 50:
        raise PerceptionError(
            f"Camera {observation.camera!r} sees too little of the workspace to find the "
            "surface objects stand on."
        )
    thin = _voxel_thin(sub)
    rng = np.random.default_rng(seed)
    n = thin.shape[0]
    idx = rng.integers(0, n, size=(iterations, 3))
    a, b, c = thin[idx[:, 0]], thin[idx[:, 1]], thin[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-9
    normals[ok] /= norm[ok, None]
    normals[normals[:, 2] < 0] *= -1.0
    ok &= normals[:, 2] >= np.cos(ws.max_tilt)
    if not np.any(ok):
        raise PerceptionError(
            f"Camera {observation.camera!r} sees no nearly horizontal surface in the workspace."
        )
    normals, a = normals[ok], a[ok]
    offsets = -np.sum(normals * a, axis=1)
    probe = thin if n <= 4000 else thin[rng.choice(n, 4000, replace=False)]
    counts = _inlier_counts(probe, normals, offsets)
    best = int(np.argmax(counts))
    normal, offset = normals[best], float(offsets[best])
    for _ in range(2):  # least-squares refinement on the inliers
        inl = thin[np.abs(thin @ normal + offset) < _INLIER]
        if inl.shape[0] < 3:
            break
        centre = inl.mean(axis=0)
        _, _, vt = np.linalg.svd(inl - centre, full_matrices=False)
        cand = vt[2] if vt[2][2] > 0 else -vt[2]
        if cand[2] < np.cos(ws.max_tilt):
            break
        normal, offset = cand, float(-cand @ centre)
    resid = sub @ normal + offset
    near = np.abs(resid) < 2.0 * _INLIER
    area = float(np.count_nonzero(np.abs(thin @ normal + offset) < _INLIER)) * _VOXEL**2
    if np.count_nonzero(near) < 30:
        raise PerceptionError(
            f"Camera {observation.camera!r} sees too little of the surface objects stand on."
        )
    r = resid[near]
    noise = float(1.4826 * np.median(np.abs(r - np.median(r))))
    offset -= float(np.median(r))  # centre the plane in its noisy inliers
    normal = np.array(normal, np.float64)
    normal.setflags(write=False)  # shared by every caller of the memo
    return SupportPlane(normal=normal, offset=offset, noise=noise, area=area)
