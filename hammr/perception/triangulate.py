"""3D positions from pixels alone: viewing rays, their intersection, range from apparent size.

Used where an object shows in the colour image but not in the depth image (a translucent
marker some renderers leave out of depth). Frames and units: pixels ``(u, v)`` with pixel
centres at integer coordinates (``K`` as in :class:`hammr.backend.Observation`); rays and
points in the robot base frame, metres; a ray is ``origin + t * direction`` with ``direction``
a unit vector and ``t > 0`` in front of the camera.

* :func:`pixel_rays`: the base-frame rays through pixels of one camera;
* :func:`intersect_rays`: the least-squares point nearest to two or more rays (cameras), with
  its residual, refused when the rays are too nearly parallel to fix a depth;
* :func:`sphere_from_silhouette`: a sphere's silhouette is a circle of rays tangent to it (a
  cone with its apex at the camera); the cone's axis is the ray through the sphere's centre and
  its half-angle ``alpha`` gives the range ``radius / sin(alpha)`` when the radius is known.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError, PerceptionError

__all__ = [
    "Ray",
    "SilhouetteCone",
    "TriangulationError",
    "intersect_rays",
    "pixel_rays",
    "silhouette_cone",
    "sphere_from_silhouette",
]

FloatArray = NDArray[np.float64]

_MIN_ANGLE = np.radians(2.0)
"""Least angle between two rays for their intersection to fix a depth (radians)."""


class TriangulationError(PerceptionError):
    """A position cannot be had from the pixels given (too few views, parallel rays, a region
    with no usable outline); no position is guessed."""


@dataclass(frozen=True)
class Ray:
    """A viewing ray in the base frame: ``origin`` (the camera centre, m) and unit
    ``direction``."""

    origin: FloatArray
    direction: FloatArray


def _check_camera(
    K: NDArray[np.floating], T: NDArray[np.floating]
) -> tuple[FloatArray, FloatArray]:
    k = np.asarray(K, dtype=np.float64)
    t = np.asarray(T, dtype=np.float64)
    if (
        k.shape != (3, 3)
        or t.shape != (4, 4)
        or not (np.all(np.isfinite(k)) and np.all(np.isfinite(t)))
    ):
        raise InvalidInputError("A camera needs a finite 3x3 K and a finite 4x4 T_base_camera.")
    if abs(np.linalg.det(k)) < 1e-12:
        raise InvalidInputError("The intrinsics K are singular.")
    return k, t


def pixel_rays(
    uv: NDArray[np.floating], intrinsics: NDArray[np.floating], T_base_camera: NDArray[np.floating]
) -> tuple[FloatArray, FloatArray]:
    """Base-frame rays through pixels ``uv (N, 2)``: ``(origin (3,), directions (N, 3) unit)``."""
    k, t = _check_camera(intrinsics, T_base_camera)
    p = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(p)):
        raise InvalidInputError("Pixel coordinates must be finite.")
    cam = np.linalg.solve(k, np.column_stack([p, np.ones(p.shape[0])]).T).T  # z = 1
    d = cam @ t[:3, :3].T
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return t[:3, 3].copy(), d


def intersect_rays(rays: Sequence[Ray]) -> tuple[FloatArray, float]:
    """The point nearest (least squares) to every ray: ``(point (3,), rms distance (m))``.

    Raises :class:`TriangulationError` with fewer than two rays, when no two rays meet at an
    angle of at least 2 degrees (the depth along them is then undetermined), or when the point
    lies behind a camera.
    """
    if len(rays) < 2:
        raise TriangulationError(
            "Triangulating a position needs the object seen by at least two cameras."
        )
    dirs = [np.asarray(r.direction, dtype=np.float64) for r in rays]
    origins = [np.asarray(r.origin, dtype=np.float64) for r in rays]
    widest = max(
        float(np.arccos(np.clip(abs(a @ b), 0.0, 1.0)))
        for i, a in enumerate(dirs)
        for b in dirs[i + 1 :]
    )
    if widest < _MIN_ANGLE:
        raise TriangulationError(
            f"The cameras' rays to the object meet at {np.degrees(widest):.1f} degrees (under "
            f"{np.degrees(_MIN_ANGLE):.0f}): too narrow a baseline to fix its depth."
        )
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for o, d in zip(origins, dirs, strict=True):
        P = np.eye(3) - np.outer(d, d)  # projects onto the plane normal to the ray
        A += P
        b += P @ o
    point = np.linalg.solve(A, b)
    ts = [float((point - o) @ d) for o, d in zip(origins, dirs, strict=True)]
    if min(ts) <= 0.0:
        raise TriangulationError("The rays meet behind a camera: the regions are not one object.")
    dist = [
        float(np.linalg.norm((point - o) - ((point - o) @ d) * d))
        for o, d in zip(origins, dirs, strict=True)
    ]
    return np.asarray(point, dtype=np.float64), float(np.sqrt(np.mean(np.square(dist))))


@dataclass(frozen=True)
class SilhouetteCone:
    """The cone of rays tangent to a round object's outline in one camera.

    Attributes:
        axis: the ray through the object's centre (base frame).
        half_angle: the cone's half-angle, radians (the object's apparent angular radius).
        rms: root-mean-square misfit of the outline's rays to the cone, radians.
        num_points: outline pixels used.
    """

    axis: Ray
    half_angle: float
    rms: float
    num_points: int

    def centre(self, radius: float) -> FloatArray:
        """Centre (m, base frame) of a sphere of ``radius`` (m) that casts this silhouette."""
        if not (np.isfinite(radius) and radius > 0.0):
            raise InvalidInputError("The radius must be a positive number of metres.")
        rng = radius / np.sin(self.half_angle)
        return np.asarray(self.axis.origin + rng * self.axis.direction, dtype=np.float64)

    def range(self, radius: float) -> float:
        """Distance (m) from the camera centre to the centre of a sphere of ``radius`` (m)."""
        return float(np.linalg.norm(self.centre(radius) - self.axis.origin))


def _outline(mask: NDArray[np.bool_], occluded: NDArray[np.bool_] | None) -> FloatArray:
    """The region's outline, pixel coordinates ``(N, 2)``, moved half a pixel outwards (to the
    pixel edges), without the points where something else (``occluded``, the image border)
    may cut it short."""
    m = np.ascontiguousarray(mask, dtype=np.uint8)
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.empty((0, 2))
    pts = max(contours, key=len).reshape(-1, 2).astype(np.float64)
    h, w = mask.shape
    keep = (pts[:, 0] > 0) & (pts[:, 1] > 0) & (pts[:, 0] < w - 1) & (pts[:, 1] < h - 1)
    if occluded is not None:
        near = cv2.dilate(occluded.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
        keep &= ~near[pts[:, 1].astype(int), pts[:, 0].astype(int)]
    pts = pts[keep]
    if pts.shape[0] == 0:
        return pts
    ys, xs = np.nonzero(mask)
    c = np.array([xs.mean(), ys.mean()])
    off = pts - c
    n = np.linalg.norm(off, axis=1, keepdims=True)
    return np.asarray(pts + 0.5 * off / np.maximum(n, 1e-9), dtype=np.float64)


def _to_strongest_edge(
    pts: FloatArray, mask: NDArray[np.bool_], strength: NDArray[np.float32]
) -> FloatArray:
    """Outline points moved along their outward direction to the strongest edge nearby."""
    ys, xs = np.nonzero(mask)
    c = np.array([xs.mean(), ys.mean()])
    off = pts - c
    n = off / np.maximum(np.linalg.norm(off, axis=1, keepdims=True), 1e-9)
    steps = np.arange(-2.5, 2.5001, 0.25)
    samples = pts[:, None, :] + steps[None, :, None] * n[:, None, :]
    g = cv2.remap(
        strength,
        samples[..., 0].astype(np.float32),
        samples[..., 1].astype(np.float32),
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    )
    best = np.argmax(g, axis=1)
    return np.asarray(samples[np.arange(pts.shape[0]), best], dtype=np.float64)


def silhouette_cone(
    mask: NDArray[np.bool_],
    intrinsics: NDArray[np.floating],
    T_base_camera: NDArray[np.floating],
    *,
    occluded: NDArray[np.bool_] | None = None,
    edge_strength: NDArray[np.floating] | None = None,
    min_points: int = 12,
) -> SilhouetteCone:
    """Fit the cone of rays tangent to a round object whose pixels are ``mask (H, W)``.

    Each outline pixel's unit ray ``r`` satisfies ``axis . r = cos(alpha)``: linear in
    ``axis / cos(alpha)``, solved by least squares. ``occluded`` marks pixels of whatever may
    hide part of the outline (the robot): outline points next to them are not used.
    ``edge_strength`` (``(H, W)``, e.g. the colour gradient's magnitude) moves each outline
    point along its outward direction, within 2.5 pixels, to where the edge is strongest
    (bilinear samples every quarter pixel): the outline then lies at the middle of the
    transition, to a fraction of a pixel, whatever the mask's threshold made of it. Raises
    :class:`TriangulationError` when too little outline is left or the fit is no cone.
    """
    if mask.ndim != 2 or mask.dtype != np.bool_:
        raise InvalidInputError("mask must be an (H, W) bool array.")
    if occluded is not None and occluded.shape != mask.shape:
        raise InvalidInputError("occluded must be an (H, W) mask like the region's.")
    pts = _outline(mask, occluded)
    if edge_strength is not None and pts.shape[0] > 0:
        if edge_strength.shape != mask.shape:
            raise InvalidInputError("edge_strength must be an (H, W) image like the mask.")
        pts = _to_strongest_edge(pts, mask, np.asarray(edge_strength, dtype=np.float32))
    if pts.shape[0] < min_points:
        raise TriangulationError(
            f"The region shows {pts.shape[0]} unobstructed outline pixels; a range from its "
            f"apparent size needs at least {min_points}."
        )
    origin, rays = pixel_rays(pts, intrinsics, T_base_camera)
    keep = np.ones(rays.shape[0], dtype=bool)
    for _ in range(3):  # refit without bites (outline points well inside the circle)
        x, *_ = np.linalg.lstsq(rays[keep], np.ones(int(keep.sum())), rcond=None)
        norm = float(np.linalg.norm(x))
        if not np.isfinite(norm) or norm < 1.0:  # cos(alpha) = 1 / norm must lie in (0, 1)
            raise TriangulationError(
                "The region's outline is not the silhouette of a round object."
            )
        axis = np.asarray(x / norm, dtype=np.float64)
        alpha = float(np.arccos(np.clip(1.0 / norm, -1.0, 1.0)))
        resid = np.arccos(np.clip(rays @ axis, -1.0, 1.0)) - alpha
        spread = 1.4826 * float(np.median(np.abs(resid[keep]))) + 1e-6
        trimmed = resid > -3.0 * spread
        if trimmed.sum() < min_points or np.array_equal(trimmed, keep):
            break
        keep = trimmed
    if alpha <= 0.0:
        raise TriangulationError("The region is too small to measure its apparent size.")
    rms = float(np.sqrt(np.mean(resid[keep] ** 2)))
    pts = pts[keep]
    # the outline must go round the axis, not only along one side of it
    k, t = _check_camera(intrinsics, T_base_camera)
    cam_axis = t[:3, :3].T @ axis
    if cam_axis[2] <= 0.0:
        raise TriangulationError("The fitted silhouette lies behind the camera.")
    centre_px = (k @ (cam_axis / cam_axis[2]))[:2]
    turn = np.arctan2(pts[:, 1] - centre_px[1], pts[:, 0] - centre_px[0])
    bins = np.unique(np.floor((turn + np.pi) / (np.pi / 4)).astype(int) % 8)
    if bins.size < 5:
        raise TriangulationError(
            "Too little of the region's outline is visible to fit its silhouette."
        )
    return SilhouetteCone(Ray(origin, axis), alpha, rms, int(pts.shape[0]))


def sphere_from_silhouette(
    mask: NDArray[np.bool_],
    intrinsics: NDArray[np.floating],
    T_base_camera: NDArray[np.floating],
    radius: float,
    *,
    occluded: NDArray[np.bool_] | None = None,
) -> FloatArray:
    """Centre (m, base frame) of a sphere of known ``radius`` (m) from its pixels in one camera.

    See :func:`silhouette_cone`; the range is ``radius / sin(half-angle)``.
    """
    cone = silhouette_cone(mask, intrinsics, T_base_camera, occluded=occluded)
    return cone.centre(radius)
