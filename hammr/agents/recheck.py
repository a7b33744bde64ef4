"""Is the scene still the one shown at approval? A cheap check before the arm moves.

In the grounded order the approver is shown a scene located from a capture of every camera.
Before moving, hammr must know that this scene still holds. Locating everything again costs a
full capture and perception; when nothing has changed, a much cheaper test gives the same
answer:

1. **The robot has not moved**: its measured tool position, orientation, joint angles and
   gripper opening are those measured when the scene was perceived (within :data:`ROBOT_SLACK`
   metres or radians).
2. **One camera sees every located object**: the first camera of the approval capture in whose
   image each located object's centre projects inside the frame, with a point of that capture
   on the object there (not hidden behind something else).
3. **That camera's new frame equals the approval frame**: no more than
   :data:`CHANGED_PIXEL_FRACTION` of the pixels differ in depth (by more than the larger of
   :data:`DEPTH_STEP` and six times the noise measured between the two frames), in whether a
   depth was measured at all, or in colour (by more than the larger of :data:`COLOR_STEP` levels
   and six times the measured noise).

When all three hold, the located objects are where they were shown: anything that moved, was
added or was swapped in that camera's view changes its frame. When any fails, the caller looks
again in full (every camera, perception), and the Motion agent holds that new scene to the
tolerance sealed at approval. What this check cannot see is a change that no pixel of the
chosen camera shows (behind the objects as that camera sees them, or outside its view); the
objects the plan acts on are in its view by (2).

Base frame, metres; images as in :class:`hammr.backend.Observation`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation, RobotState

if TYPE_CHECKING:
    from hammr.agents.perception import SceneEstimate
    from hammr.perception.ground import Object3D

__all__ = [
    "CHANGED_PIXEL_FRACTION",
    "COLOR_STEP",
    "DEPTH_STEP",
    "ROBOT_SLACK",
    "SceneCheck",
    "StillThere",
    "check_unchanged",
    "frame_change",
    "object_pixels_moved",
    "robot_moved",
    "watching_camera",
]

ROBOT_SLACK = 1e-3
"""m (positions, opening) or rad (joints, rotation entries): how far the measured robot may
differ between two states that count as the robot not having moved."""

DEPTH_STEP = 0.004
"""m: the smallest depth difference counted as a change where the depth is exact."""

COLOR_STEP = 24
"""8-bit levels: the smallest colour difference (any channel) counted as a change."""

CHANGED_PIXEL_FRACTION = 1e-4
"""Of the frame's pixels, how many may differ before the frame counts as changed (30 pixels at
640 x 480: far fewer than any object of a few centimetres covers)."""

_NOISE_SIGMAS = 6.0
_MAD_TO_SIGMA = 1.4826


@dataclass(frozen=True)
class SceneCheck:
    """The answer of :func:`check_unchanged`.

    Attributes:
        unchanged: the scene shown at approval still holds (the three conditions of the module
            docs); ``False``: look again in full.
        camera: the camera compared, or ``None`` when none was.
        changed_pixels: pixels of that camera's frame counted as changed (0 when none compared).
        reason: why the scene counts as changed, or a sentence on what was compared.
    """

    unchanged: bool
    camera: str | None
    changed_pixels: int
    reason: str


def robot_moved(
    before: RobotState | None, now: RobotState | None, slack: float = ROBOT_SLACK
) -> str | None:
    """What moved between two measured states (a sentence), or ``None`` when nothing did; a
    state that is no :class:`RobotState` counts as moved."""
    if not isinstance(before, RobotState) or not isinstance(now, RobotState):
        return "the robot's state was not measured"
    pairs = (
        ("tool position", before.tool_position, now.tool_position),
        ("tool orientation", before.tool_rotation, now.tool_rotation),
        ("joint angles", before.joint_positions, now.joint_positions),
        ("gripper opening", before.gripper_opening, now.gripper_opening),
    )
    for name, a, b in pairs:
        x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        if x.shape != y.shape or not np.all(np.isfinite(y)):
            return f"the robot's {name} is no longer measured as before"
        if x.size and float(np.max(np.abs(x - y))) > slack:
            return f"the robot's {name} changed by {float(np.max(np.abs(x - y))):.4f}"
    if before.holding != now.holding:
        return "the gripper's holding state changed"
    return None


def watching_camera(observations: Sequence[Observation], scene: SceneEstimate) -> int | None:
    """Index of the first observation that sees the centre of every located object (inside the
    frame, with one of its points on the object there), or ``None``."""
    objects = [o for instances in scene.objects.values() for o in instances]
    if not objects:
        return None
    for i, obs in enumerate(observations):
        if all(_sees(obs, o.position, float(np.linalg.norm(o.size)) / 2.0) for o in objects):
            return i
    return None


def _sees(obs: Observation, position: NDArray[np.float64], radius: float) -> bool:
    """A point of ``obs`` within ``radius`` + 1 cm of ``position`` near where it projects."""
    position = np.asarray(position, dtype=np.float64)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        return False
    T = np.asarray(obs.T_base_camera, dtype=np.float64)
    K = np.asarray(obs.intrinsics, dtype=np.float64)
    p = T[:3, :3].T @ (position - T[:3, 3])
    if not p[2] > 0.0:
        return False
    h, w = obs.depth.shape
    pixel = (K[0, 0] * p[0] / p[2] + K[0, 2], K[1, 1] * p[1] / p[2] + K[1, 2])
    if not (np.all(np.isfinite(pixel)) and 0 <= pixel[0] < w - 0.5 and 0 <= pixel[1] < h - 0.5):
        return False
    u, v = round(float(pixel[0])), round(float(pixel[1]))
    r = 3
    window = np.asarray(obs.points[max(v - r, 0) : v + r + 1, max(u - r, 0) : u + r + 1])
    with np.errstate(invalid="ignore"):
        distance = np.linalg.norm(window.reshape(-1, 3) - position, axis=1)
        return bool(np.any(distance <= radius + 0.01))


def frame_change(before: Observation, after: Observation) -> int:
    """How many pixels differ between two frames of one camera beyond their noise (see the
    module docs); every pixel counts as changed when the frames differ in size or pose."""
    if (
        before.depth.shape != after.depth.shape
        or before.rgb.shape != after.rgb.shape
        or not np.allclose(before.T_base_camera, after.T_base_camera, atol=ROBOT_SLACK)
        or not np.allclose(before.intrinsics, after.intrinsics)
    ):
        return int(after.depth.size)
    z0 = np.asarray(before.depth, dtype=np.float32)
    z1 = np.asarray(after.depth, dtype=np.float32)
    valid0, valid1 = z0 > 0.0, z1 > 0.0
    both = valid0 & valid1
    changed = valid0 != valid1
    if both.any():
        dz = np.abs(z1 - z0)
        relative = dz[both] / z0[both]
        sigma = _MAD_TO_SIGMA * float(np.median(relative)) / np.sqrt(2.0)  # one frame's noise
        step = np.maximum(DEPTH_STEP, _NOISE_SIGMAS * np.sqrt(2.0) * sigma * z0)
        changed |= both & (dz > step)
    c0, c1 = np.asarray(before.rgb), np.asarray(after.rgb)
    if c0.dtype == np.uint8 and c1.dtype == np.uint8 and c0.ndim == 3:
        dc = np.maximum(c0, c1)
        dc -= np.minimum(c0, c1)  # |after - before| per channel, exactly, in 8 bits
        median = _median_of_bytes(dc)
    else:
        dc = np.abs(c1.astype(np.int16) - c0.astype(np.int16))
        median = float(np.median(dc))
    color_sigma = _MAD_TO_SIGMA * median / np.sqrt(2.0)
    color_step = max(float(COLOR_STEP), _NOISE_SIGMAS * np.sqrt(2.0) * color_sigma)
    if dc.dtype == np.uint8:  # a whole-level step: a level above floor(step) is above step
        most = dc[..., 0].copy()
        for channel in range(1, dc.shape[-1]):
            np.maximum(most, dc[..., channel], out=most)
        changed |= most > min(math.floor(color_step), 255)
    else:
        changed |= np.any(dc > color_step, axis=-1)
    return int(np.count_nonzero(changed))


def _median_of_bytes(values: NDArray[np.uint8]) -> float:
    """``np.median`` of 8-bit values, from their histogram (the same number, for less)."""
    cumulative = np.cumsum(np.bincount(values.reshape(-1), minlength=256))
    n = int(cumulative[-1])
    if n == 0:
        return math.nan
    low = int(np.searchsorted(cumulative, (n - 1) // 2, side="right"))
    high = int(np.searchsorted(cumulative, n // 2, side="right"))
    return (low + high) / 2.0


def check_unchanged(
    shown: Sequence[Observation],
    scene: SceneEstimate,
    state_before: RobotState | None,
    state_now: RobotState | None,
    capture: Callable[[str], Observation],
) -> SceneCheck:
    """Whether the scene located from ``shown`` (captured with the robot at ``state_before``)
    still holds now, capturing at most one camera through ``capture(camera)``."""
    moved = robot_moved(state_before, state_now)
    if moved is not None:
        return SceneCheck(False, None, 0, moved)
    index = watching_camera(shown, scene)
    if index is None:
        return SceneCheck(False, None, 0, "no single camera sees every located object")
    before = shown[index]
    after = capture(before.camera)
    changed = frame_change(before, after)
    allowed = int(CHANGED_PIXEL_FRACTION * before.depth.size)
    if changed > allowed:
        return SceneCheck(
            False,
            before.camera,
            changed,
            f"{changed} pixels of the {before.camera} camera changed since approval",
        )
    return SceneCheck(
        True,
        before.camera,
        changed,
        f"the {before.camera} camera's frame is as shown ({changed} pixels differ) and the "
        "robot has not moved",
    )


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
    sides, never the table beside it. Each is compared in depth as in :func:`frame_change`:
    the same depth within the larger of :data:`DEPTH_STEP` and six sigmas of the noise measured
    between the frames, farther (moved), or nearer or unmeasured (hidden). ``None`` when the
    frames are not of one camera at one pose (a camera that moved).
    """
    if (
        before.depth.shape != after.depth.shape
        or not np.allclose(before.T_base_camera, after.T_base_camera, atol=ROBOT_SLACK)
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
