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

What a backend says about itself and its reach is checked too: its
:class:`~hammr.backend.Capabilities` (an approach of ``"down"`` or ``"any"``, a tilt in
``[0, pi/2]`` rad, a yaw range ``None`` or ``low <= high`` finite radians, speeds finite and
``> 0`` m/s with the default no more than the maximum, and a ``position_tolerance`` in
``(0, MAX_POSITION_TOLERANCE]`` m: a backend cannot widen what "arrived" means), and every
:class:`~hammr.backend.Reachability` answer (``reachable`` a bool, ``reason`` and ``assist``
``None`` or a string): a malformed answer is never read as a yes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Capabilities, Observation, Reachability, RobotState
from hammr.errors import BackendError
from hammr.grounded import DEFAULT_TOLERANCE

__all__ = [
    "MAX_POSITION_TOLERANCE",
    "RIGID_SLACK",
    "checked_capabilities",
    "checked_observation",
    "checked_reachability",
    "checked_state",
]

RIGID_SLACK = 1e-3
"""How far ``R^T R`` of a camera pose may be off the identity (and its determinant off 1)."""

MAX_POSITION_TOLERANCE = DEFAULT_TOLERANCE
"""The widest ``Capabilities.position_tolerance`` a backend may state, m: the tolerance a
grounded plan is approved with by default (2 cm). A backend stating more is at fault before
anything moves."""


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


def checked_capabilities(caps: object) -> Capabilities:
    """``caps`` when they are well-formed capabilities; BackendError saying what is not."""
    if not isinstance(caps, Capabilities):
        raise BackendError(
            f"The robot backend's capabilities are a {type(caps).__name__}, not "
            "hammr.backend.Capabilities. Fix the backend's capabilities."
        )
    problem = _capabilities_problem(caps)
    if problem is not None:
        raise BackendError(
            f"The robot backend states malformed capabilities: {problem}. Fix the backend's "
            "capabilities; nothing was moved."
        )
    return caps


def checked_reachability(answer: object) -> Reachability:
    """``answer`` when it is a well-formed reachable() answer; BackendError saying what is not."""
    problem = _reachability_problem(answer)
    if problem is not None:
        raise BackendError(
            f"The robot backend's reachable() answered malformed: {problem}. Fix the backend's "
            "reachable(); nothing was moved on that answer."
        )
    assert isinstance(answer, Reachability)
    return answer


def _is_number(value: object) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(
        value, (int, float, np.integer, np.floating)
    )


def _capabilities_problem(caps: Capabilities) -> str | None:
    tolerance = caps.position_tolerance
    if not (_is_number(tolerance) and 0.0 < float(tolerance) <= MAX_POSITION_TOLERANCE):
        return (
            f"position_tolerance is {tolerance!r}; it must be a distance in "
            f"(0, {MAX_POSITION_TOLERANCE}] m"
        )
    if caps.approach not in ("down", "any"):
        return f"approach is {caps.approach!r}, not 'down' or 'any'"
    tilt = caps.max_tilt
    if not (_is_number(tilt) and 0.0 <= float(tilt) <= math.pi / 2):
        return f"max_tilt is {tilt!r}; it must be an angle in [0, pi/2] rad"
    yaws = caps.yaw_range
    if yaws is not None and (
        not isinstance(yaws, (tuple, list))
        or len(yaws) != 2
        or not all(_is_number(y) and math.isfinite(float(y)) for y in yaws)
        or not float(yaws[0]) <= float(yaws[1])
    ):
        return f"yaw_range is {yaws!r}; it must be None or (low, high) finite rad, low <= high"
    speeds = (caps.default_speed, caps.max_speed)
    if not all(_is_number(v) and math.isfinite(float(v)) and float(v) > 0.0 for v in speeds):
        return f"default_speed and max_speed are {speeds!r}; they must be finite and > 0 m/s"
    if float(caps.default_speed) > float(caps.max_speed):
        return f"default_speed {caps.default_speed!r} m/s exceeds max_speed {caps.max_speed!r}"
    return None


def _reachability_problem(answer: object) -> str | None:
    if not isinstance(answer, Reachability):
        return f"got {type(answer).__name__}, not a Reachability"
    if not isinstance(answer.reachable, (bool, np.bool_)):
        return f"reachable is {answer.reachable!r}, not True or False"
    for name in ("reason", "assist"):
        value = getattr(answer, name)
        if value is not None and not isinstance(value, str):
            return f"{name} is {value!r}, not None or a sentence"
    return None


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
