"""What a robot backend answers is checked before anyone uses it.

A camera frame or a measured state of the wrong type, shape, dtype or with non-finite numbers
is a fault of the backend, never of whoever called hammr: these checks raise
:class:`~hammr.errors.BackendError`, which :func:`hammr.pipeline.run` and the Motion agent
treat like any other backend fault (halt, ``stop()``, a failed result, an audit record).

What is checked is what :class:`~hammr.backend.Observation` and
:class:`~hammr.backend.RobotState` declare (base frame, metres, radians): ``rgb`` an
``(H, W, 3)`` uint8 image, ``depth`` ``(H, W)`` float32, finite and ``>= 0``, ``points``
``(H, W, 3)`` float32 and finite wherever a depth was measured, ``intrinsics`` a finite
``(3, 3)`` pinhole matrix with positive focal lengths, ``T_base_camera`` a finite rigid
``(4, 4)`` transform, ``robot_mask`` ``None`` or an ``(H, W)`` bool mask; a state's tool
position ``(3,)``, rotation ``(3, 3)``, yaw and gripper opening finite, ``holding`` a bool.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation, RobotState
from hammr.errors import BackendError

__all__ = ["RIGID_SLACK", "checked_observation", "checked_state"]

RIGID_SLACK = 1e-3
"""How far ``R^T R`` of a camera pose may be off the identity (and its determinant off 1)."""


def checked_observation(obs: object, camera: str) -> Observation:
    """``obs`` when it is a well-formed frame of ``camera``; BackendError saying what is not."""
    problem = _observation_problem(obs, camera)
    if problem is not None:
        raise BackendError(
            f"The robot backend returned a malformed observation for camera {camera!r}: "
            f"{problem}. Fix the backend's camera; nothing was perceived from it."
        )
    assert isinstance(obs, Observation)
    return obs


def checked_state(state: object) -> RobotState:
    """``state`` when it is a well-formed measured state; BackendError saying what is not."""
    if not isinstance(state, RobotState):
        raise BackendError(
            f"The robot backend's get_state returned {type(state).__name__}, not a RobotState. "
            "Fix the backend's get_state."
        )
    problem = _state_problem(state)
    if problem is not None:
        raise BackendError(
            f"The robot backend's get_state reported a malformed state: {problem}. Fix the "
            "backend's get_state."
        )
    assert isinstance(state, RobotState)
    return state


def _array(value: object, name: str) -> NDArray[Any]:
    if not isinstance(value, np.ndarray):
        raise _Bad(f"{name} is a {type(value).__name__}, not a numpy array")
    return value


class _Bad(Exception):
    """What is wrong with one answer (internal: turned into a BackendError)."""


def _observation_problem(obs: object, camera: str) -> str | None:
    if not isinstance(obs, Observation):
        return f"got {type(obs).__name__}, not an Observation"
    if obs.camera != camera:
        return f"it says it is camera {obs.camera!r}"
    try:
        rgb = _array(obs.rgb, "rgb")
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8 or rgb.size == 0:
            return f"rgb must be an (H, W, 3) uint8 image, got {rgb.shape} {rgb.dtype}"
        h, w = rgb.shape[:2]
        depth = _array(obs.depth, "depth")
        if depth.shape != (h, w) or depth.dtype != np.float32:
            return f"depth must be ({h}, {w}) float32, got {depth.shape} {depth.dtype}"
        with np.errstate(invalid="ignore"):
            if not np.all(np.isfinite(depth)) or np.any(depth < 0.0):
                return "depth must be finite and >= 0 m (0 where nothing was hit)"
        points = _array(obs.points, "points")
        if points.shape != (h, w, 3) or points.dtype != np.float32:
            return f"points must be ({h}, {w}, 3) float32, got {points.shape} {points.dtype}"
        if not np.all(np.isfinite(points[depth > 0.0])):
            return "points must be finite wherever a depth was measured"
        return _camera_problem(obs) or _mask_problem(obs.robot_mask, h, w)
    except _Bad as exc:
        return str(exc)


def _numeric(value: object, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    array = _array(value, name)
    if array.shape != shape or array.dtype.kind not in "fiu":
        raise _Bad(f"{name} must be a {shape} array of numbers, got {array.shape} {array.dtype}")
    out = array.astype(np.float64)
    if not np.all(np.isfinite(out)):
        raise _Bad(f"{name} must be finite")
    return out


def _camera_problem(obs: Observation) -> str | None:
    K = _numeric(obs.intrinsics, "intrinsics", (3, 3))
    if not (K[0, 0] > 0.0 and K[1, 1] > 0.0) or not np.allclose(K[2], (0.0, 0.0, 1.0)):
        return "intrinsics must be a pinhole K (positive focal lengths, last row 0 0 1)"
    T = _numeric(obs.T_base_camera, "T_base_camera", (4, 4))
    R = T[:3, :3]
    if not np.allclose(T[3], (0.0, 0.0, 0.0, 1.0), atol=RIGID_SLACK):
        return "T_base_camera's last row must be 0 0 0 1"
    if np.max(np.abs(R.T @ R - np.eye(3))) > RIGID_SLACK or abs(np.linalg.det(R) - 1) > RIGID_SLACK:
        return "T_base_camera must be rigid (an orthonormal rotation of determinant +1)"
    return None


def _mask_problem(mask: object, h: int, w: int) -> str | None:
    if mask is None:
        return None
    array = _array(mask, "robot_mask")
    if array.shape != (h, w) or array.dtype != np.bool_:
        return f"robot_mask must be None or ({h}, {w}) bool, got {array.shape} {array.dtype}"
    return None


def _state_problem(state: RobotState) -> str | None:
    try:
        _numeric(np.asarray(state.tool_position), "tool_position", (3,))
        _numeric(np.asarray(state.tool_rotation), "tool_rotation", (3, 3))
        joints = np.asarray(state.joint_positions)
        _numeric(joints, "joint_positions", joints.shape[:1] if joints.ndim == 1 else (-1,))
    except (_Bad, TypeError, ValueError) as exc:
        return str(exc)
    for name in ("tool_yaw", "gripper_opening", "time"):
        value = getattr(state, name)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            return f"{name} is a {type(value).__name__}, not a number"
        if not math.isfinite(float(value)):
            return f"{name} must be finite, got {value!r}"
    if not isinstance(state.holding, (bool, np.bool_)):
        return f"holding is a {type(state.holding).__name__}, not a bool"
    return None
