"""Whether what one camera saw of an object is still there: the stack re-look's evidence.

Between stack cycles the Perception agent looks again (:meth:`hammr.agents.PerceptionAgent.
relocate`); a block that the fixed cameras show unmoved keeps its earlier estimate
(:func:`hammr.agents.perception.unmoved`). The evidence is per camera: the pixels of the earlier
frame that saw the block's upper part, compared in depth with the same pixels of the later
frame. Base frame, metres; images as in :class:`hammr.backend.Observation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hammr.backend import Observation

if TYPE_CHECKING:
    from hammr.perception.ground import Object3D

__all__ = ["DEPTH_STEP", "POSE_SLACK", "StillThere", "object_pixels_moved"]

POSE_SLACK = 1e-3
"""m (translation) or unitless (rotation entries): how far a camera's pose may differ between
two frames that count as taken from one pose."""

DEPTH_STEP = 0.004
"""m: the smallest depth difference counted as a change where the depth is exact."""

_NOISE_SIGMAS = 6.0
_MAD_TO_SIGMA = 1.4826


@dataclass(frozen=True)
class StillThere:
    """The answer of :func:`object_pixels_moved` for one camera.

    Attributes:
        pixels: pixels of the earlier frame that saw the object's upper part.
        same: of them, those whose depth now is the earlier one (within the noise).
        moved: those that now see farther (what stood there is gone, or moved off them).
        hidden: those that now see nearer (something in front: the arm, a stack) or nothing.
    """

    pixels: int
    same: int
    moved: int
    hidden: int


def object_pixels_moved(
    before: Observation, after: Observation, obj: Object3D
) -> StillThere | None:
    """Whether what one camera saw of ``obj`` in ``before`` is still there in ``after``.

    The object's pixels are those of ``before`` whose points lie inside its measured box
    (footprint ``size[:2]`` turned by ``yaw``, less :data:`_EDGE` at each side, a disc for no
    yaw) above the lower :data:`_LOW_SHARE` of its height: its top and the upper part of its
    sides, never the table beside it. Each is compared in depth: the same depth within the
    larger of :data:`DEPTH_STEP` and six sigmas of the noise measured between the frames,
    farther (moved), or nearer or unmeasured (hidden). ``None`` when the frames are not of one
    camera at one pose (a camera that moved).
    """
    if (
        before.depth.shape != after.depth.shape
        or not np.allclose(before.T_base_camera, after.T_base_camera, atol=POSE_SLACK)
        or not np.allclose(before.intrinsics, after.intrinsics)
    ):
        return None
    window = _window(before, obj)
    if window is None:
        return StillThere(0, 0, 0, 0)
    rows, cols = window
    pts = np.asarray(before.points[rows, cols], dtype=np.float64)
    d = pts[..., :2] - np.asarray(obj.position[:2], dtype=np.float64)
    half = np.asarray(obj.size[:2], dtype=np.float64) / 2.0 - _EDGE
    if obj.yaw is None:
        inside = np.hypot(d[..., 0], d[..., 1]) <= float(half.max())
    else:
        c, s = math.cos(float(obj.yaw)), math.sin(float(obj.yaw))
        u, v = c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]
        inside = (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])
    height = float(obj.size[2])
    low = float(obj.top_z) - (1.0 - _LOW_SHARE) * height
    with np.errstate(invalid="ignore"):
        on = inside & (pts[..., 2] > low) & (pts[..., 2] < float(obj.top_z) + _EDGE)
    z0 = np.asarray(before.depth[rows, cols], dtype=np.float64)
    z1 = np.asarray(after.depth[rows, cols], dtype=np.float64)
    on &= z0 > 0.0
    n = int(np.count_nonzero(on))
    if n == 0:
        return StillThere(0, 0, 0, 0)
    # one frame's relative depth noise, from every fourth row and column of the whole frames
    s0 = np.asarray(before.depth[::4, ::4], dtype=np.float64)
    s1 = np.asarray(after.depth[::4, ::4], dtype=np.float64)
    both = (s0 > 0.0) & (s1 > 0.0)
    relative = np.abs(s1[both] - s0[both]) / s0[both]
    sigma = _MAD_TO_SIGMA * float(np.median(relative)) / np.sqrt(2.0) if relative.size else 0.0
    a, b = z0[on], z1[on]
    step = np.maximum(DEPTH_STEP, _NOISE_SIGMAS * np.sqrt(2.0) * sigma * a)
    seen = b > 0.0
    same = seen & (np.abs(b - a) <= step)
    moved = seen & (b - a > step)
    return StillThere(n, int(same.sum()), int(moved.sum()), n - int(same.sum() + moved.sum()))


def _window(obs: Observation, obj: Object3D) -> tuple[slice, slice] | None:
    """The rows and columns of ``obs`` onto which ``obj``'s box (its footprint's disc, from
    its underside to its top) projects, a few pixels wider; ``None`` when none of it lies
    in front of the camera."""
    T = np.asarray(obs.T_base_camera, dtype=np.float64)
    K = np.asarray(obs.intrinsics, dtype=np.float64)
    r = float(np.hypot(obj.size[0], obj.size[1])) / 2.0
    x, y = float(obj.position[0]), float(obj.position[1])
    top, bottom = float(obj.top_z), float(obj.top_z) - float(obj.size[2])
    corners = np.array(
        [[x + dx, y + dy, z] for dx in (-r, r) for dy in (-r, r) for z in (bottom, top)]
    )
    p = (corners - T[:3, 3]) @ T[:3, :3]
    if not np.all(p[:, 2] > 1e-6):
        return None
    u = K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2]
    v = K[1, 1] * p[:, 1] / p[:, 2] + K[1, 2]
    h, w = obs.depth.shape
    c0, c1 = max(int(np.floor(u.min())) - 3, 0), min(int(np.ceil(u.max())) + 4, w)
    r0, r1 = max(int(np.floor(v.min())) - 3, 0), min(int(np.ceil(v.max())) + 4, h)
    if c0 >= c1 or r0 >= r1:
        return None
    return slice(r0, r1), slice(c0, c1)


_EDGE = 0.003
"""m: how far inside an object's measured footprint its pixels are taken (its edges may be
the table's, or a neighbour's, in the earlier frame)."""

_LOW_SHARE = 0.3
"""The lower share of an object's height left out of its pixels (where the table's noisy
points and a view's lowest side rows lie)."""
