"""Whether a camera sees an object: its field of view, then rays past everything drawn.

Used when laying out an episode: a task that needs an object seen (ReachTarget's target, which
floats where the arm at its home posture can hide it) has its layout drawn again when no camera
sees that object at the start, as a task description promises an object in view. World frame,
metres. MuJoCo cameras look along their frame's -z with +y up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["DRAWN_GROUPS", "seen"]

DRAWN_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)
"""Geom groups the cameras draw (MuJoCo's default: 0, 1 and 2); group 3 holds collision-only
geoms, which no camera shows and which hide nothing."""

_SHARE = 0.7
"""Of the geom's bounding radius: how far off its centre the side rays aim."""
MOST_RAYS = 3
"""Of the five rays at a geom (its centre and four side points): how many must reach it for a
camera to see it: most of it, not a sliver past the arm's edge."""


def _in_view(
    model: mujoco.MjModel, data: mujoco.MjData, cam: int, point: NDArray[np.float64], aspect: float
) -> bool:
    """``point`` (world) lies inside camera ``cam``'s field of view."""
    local = data.cam_xmat[cam].reshape(3, 3).T @ (point - data.cam_xpos[cam])
    if local[2] >= 0.0:
        return False  # behind the camera
    half_y = math.tan(math.radians(float(model.cam_fovy[cam])) / 2.0)
    return abs(local[1] / -local[2]) <= half_y and abs(local[0] / -local[2]) <= half_y * aspect


def seen(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: str,
    cameras: Sequence[str],
    aspect: float,
) -> bool:
    """Whether any of ``cameras`` (image width / height ``aspect``) sees most of a geom of
    ``body``: of five rays from the camera, to the geom's centre and to four points ``_SHARE``
    of its bounding radius off it across the line of sight, at least ``MOST_RAYS`` lie inside
    the field of view and meet that geom first among the drawn geoms. ``data`` must be
    forwarded (positions current)."""
    body_id = model.body(body).id
    geoms = np.flatnonzero(model.geom_bodyid == body_id)
    hit = np.array([-1], dtype=np.int32)
    for name in cameras:
        cam = model.camera(name).id
        eye = np.array(data.cam_xpos[cam])
        for g in geoms:
            if not DRAWN_GROUPS[min(int(model.geom_group[g]), 5)]:
                continue
            centre = np.array(data.geom_xpos[g])
            sight = centre - eye
            across = np.cross(sight, [0.0, 0.0, 1.0])
            if float(np.linalg.norm(across)) < 1e-9:
                across = np.cross(sight, [1.0, 0.0, 0.0])
            across /= np.linalg.norm(across)
            up = np.cross(across, sight / np.linalg.norm(sight))
            r = _SHARE * float(model.geom_rbound[g])
            reached = 0
            for offset in (np.zeros(3), r * across, -r * across, r * up, -r * up):
                target = centre + offset
                if not _in_view(model, data, cam, target, aspect):
                    continue
                mujoco.mj_ray(model, data, eye, target - eye, DRAWN_GROUPS, 1, -1, hit)
                reached += int(hit[0]) == g
            if reached >= MOST_RAYS:
                return True
    return False
