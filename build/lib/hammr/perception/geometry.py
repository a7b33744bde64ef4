"""Camera geometry: projection, back-projection and rigid transforms.

Conventions (as in :mod:`hammr.backend`): camera frames follow OpenCV (x right, y down, z along
the optical axis); a pixel ``(u, v)`` is the column and row of the pixel *centre* grid used by
the intrinsics ``K``; depth is the distance along the optical axis in metres. ``T_a_b`` is the
``(4, 4)`` homogeneous transform that maps points expressed in frame ``b`` to frame ``a``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hammr.errors import InvalidInputError

__all__ = [
    "backproject",
    "depth_to_points_camera",
    "invert_transform",
    "points_base_from_depth",
    "project_points",
    "transform_points",
]

FloatArray = NDArray[np.float64]


def _as_transform(T: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(T, dtype=np.float64)
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be a finite (4, 4) homogeneous transform.")
    if not np.allclose(arr[3], (0.0, 0.0, 0.0, 1.0)):
        raise InvalidInputError(f"{name} must have last row (0, 0, 0, 1).")
    return arr


def _as_intrinsics(K: ArrayLike) -> FloatArray:
    arr = np.asarray(K, dtype=np.float64)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise InvalidInputError("Intrinsics K must be a finite (3, 3) matrix.")
    if arr[0, 0] <= 0.0 or arr[1, 1] <= 0.0:
        raise InvalidInputError("Intrinsics K must have positive focal lengths K[0,0], K[1,1].")
    return arr


def _as_points(points: ArrayLike) -> FloatArray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidInputError("Points must be an array of shape (..., 3).")
    return arr


def invert_transform(T: ArrayLike) -> FloatArray:
    """Inverse of a rigid ``(4, 4)`` transform (``T_b_a`` from ``T_a_b``)."""
    arr = _as_transform(T, "T")
    R = arr[:3, :3]
    t = arr[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


def transform_points(T_a_b: ArrayLike, points_b: ArrayLike) -> FloatArray:
    """Map points ``(..., 3)`` from frame ``b`` to frame ``a``; NaN stays NaN."""
    T = _as_transform(T_a_b, "T_a_b")
    p = _as_points(points_b)
    return np.asarray(p @ T[:3, :3].T + T[:3, 3], dtype=np.float64)


def project_points(
    points_base: ArrayLike, K: ArrayLike, T_base_camera: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Project base-frame points ``(..., 3)`` into the image.

    Returns:
        ``(uv, depth)``: pixel coordinates ``(..., 2)`` (column, row) and depth along the optical
        axis ``(...)`` in metres. Points behind the camera (depth <= 0) get NaN pixels.
    """
    Kc = _as_intrinsics(K)
    p_cam = transform_points(invert_transform(T_base_camera), points_base)
    z = p_cam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = Kc[0, 0] * p_cam[..., 0] / z + Kc[0, 1] * p_cam[..., 1] / z + Kc[0, 2]
        v = Kc[1, 1] * p_cam[..., 1] / z + Kc[1, 2]
    uv = np.stack([u, v], axis=-1)
    uv[z <= 0.0] = np.nan
    return uv, z


def backproject(uv: ArrayLike, depth: ArrayLike, K: ArrayLike) -> FloatArray:
    """Camera-frame points ``(..., 3)`` of pixels ``uv (..., 2)`` at ``depth (...)`` metres.

    ``p_camera = depth * K^-1 @ [u, v, 1]``; a depth of 0 (no hit) or NaN gives NaN.
    """
    Kc = _as_intrinsics(K)
    uv_arr = np.asarray(uv, dtype=np.float64)
    d = np.asarray(depth, dtype=np.float64)
    if uv_arr.ndim == 0 or uv_arr.shape[-1] != 2:
        raise InvalidInputError("Pixels uv must be an array of shape (..., 2).")
    if d.shape != uv_arr.shape[:-1]:
        raise InvalidInputError("depth must have the shape of uv without its last axis.")
    fx, fy, s, cx, cy = Kc[0, 0], Kc[1, 1], Kc[0, 1], Kc[0, 2], Kc[1, 2]
    y = (uv_arr[..., 1] - cy) / fy
    x = (uv_arr[..., 0] - cx - s * y) / fx
    d = np.where(d > 0.0, d, np.nan)
    return np.stack([x * d, y * d, d], axis=-1)


def depth_to_points_camera(depth: ArrayLike, K: ArrayLike) -> FloatArray:
    """``(H, W, 3)`` camera-frame point image of a ``(H, W)`` depth map (NaN where no hit)."""
    d = np.asarray(depth, dtype=np.float64)
    if d.ndim != 2:
        raise InvalidInputError("depth must be a 2-D (H, W) array in metres.")
    h, w = d.shape
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    return backproject(np.stack([u, v], axis=-1), d, K)


def points_base_from_depth(depth: ArrayLike, K: ArrayLike, T_base_camera: ArrayLike) -> FloatArray:
    """``(H, W, 3)`` base-frame point image of a depth map through the camera-to-base pose."""
    return transform_points(T_base_camera, depth_to_points_camera(depth, K))
