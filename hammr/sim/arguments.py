"""Checks of what callers hand the simulated backend: numbers, targets, approaches, speeds.

Each check returns the value in the form the backend uses or raises
:class:`~hammr.errors.InvalidInputError` (:class:`~hammr.errors.WorkspaceError` for a target
outside the workspace) with a sentence that says what is accepted. Positions are in the robot
base frame, metres; angles in radians; speeds in m/s.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError, WorkspaceError
from hammr.sim.workspace import MAX_TILT, Workspace

__all__ = ["MAX_SPEED", "check_approach", "check_speed", "check_target", "is_int", "real"]

MAX_SPEED = 1.0
"""Highest tool speed a move accepts, m/s."""


def is_int(value: object) -> bool:
    """Whether ``value`` is an integer (not a bool)."""
    return isinstance(value, Integral) and not isinstance(value, bool)


def real(value: object) -> float | None:
    """``value`` as a float when it is a real number (not a bool), else ``None``."""
    if isinstance(value, Real) and not isinstance(value, bool):
        return float(value)
    return None


def check_speed(speed: object) -> float:
    """``speed`` as a float of m/s in ``(0, MAX_SPEED]``."""
    value = real(speed)
    if value is None or not 0 < value <= MAX_SPEED:  # NaN fails the comparison too
        raise InvalidInputError(
            f"speed must be a number of m/s in (0, {MAX_SPEED}], got {speed!r}."
        )
    return value


def check_target(
    position: object,
    yaw: object,
    speed: object,
    *,
    default_speed: float,
    workspace: Workspace,
    check_bounds: bool = True,
) -> tuple[NDArray[np.float64], float | None, float]:
    """``(target, yaw, speed)`` of a move: three finite numbers (base frame, m), ``None`` or a
    finite yaw (rad), and the speed (``None``: ``default_speed``), m/s; with ``check_bounds``
    a target outside ``workspace`` raises :class:`WorkspaceError`."""
    try:
        raw = np.asarray(position)
    except (TypeError, ValueError):
        raw = np.asarray(None)
    if raw.shape != (3,) or raw.dtype.kind not in "iuf":
        raise InvalidInputError(
            f"position must be three numbers (x, y, z) in metres in the base frame, "
            f"got {position!r}."
        )
    target = raw.astype(float)
    if not np.all(np.isfinite(target)):
        raise InvalidInputError(
            f"position must be finite (no NaN or infinity), got {target.tolist()}."
        )
    yaw_value = real(yaw)
    if yaw is not None and (yaw_value is None or not math.isfinite(yaw_value)):
        raise InvalidInputError(f"yaw must be None or a finite angle in radians, got {yaw!r}.")
    speed_value = check_speed(default_speed if speed is None else speed)
    problems = workspace.violations(target) if check_bounds else []
    if problems:
        raise WorkspaceError(
            f"Target {np.round(target, 4).tolist()} m is outside the reachable workspace: "
            f"{'; '.join(problems)}. The workspace is {workspace.describe()}."
        )
    return target, yaw_value, speed_value


def check_approach(approach: object) -> NDArray[np.float64]:
    """``approach`` as a unit base-frame vector within ``MAX_TILT`` of straight down
    (``None``: straight down)."""
    if approach is None:
        return np.array([0.0, 0.0, -1.0])
    try:
        raw = np.asarray(approach, dtype=float)
    except (TypeError, ValueError):
        raw = np.asarray(None)
    if raw.shape != (3,) or not np.all(np.isfinite(raw.astype(float, copy=False))):
        raise InvalidInputError(
            f"approach must be None or three finite numbers (a unit vector in the base "
            f"frame), got {approach!r}."
        )
    norm = float(np.linalg.norm(raw))
    if abs(norm - 1.0) > 1e-3:
        raise InvalidInputError(
            f"approach must be a unit vector (length 1), got length {norm:.4f}."
        )
    direction = raw / norm
    tilt = math.acos(max(-1.0, min(1.0, -float(direction[2]))))
    if tilt > MAX_TILT + 1e-9:
        raise InvalidInputError(
            f"approach is tilted {math.degrees(tilt):.1f} deg from straight down; this arm "
            f"takes at most {math.degrees(MAX_TILT):.0f} deg (capabilities.max_tilt)."
        )
    if tilt < 1e-9:
        direction = np.array([0.0, 0.0, -1.0])
    return direction
