"""The RobotBackend protocol's data as JSON, both ways: what the server sends, what
:class:`~hammr.mcp.backend.McpBackend` rebuilds. Base frame, metres, radians, seconds.

Errors cross as text: the server's tool error reads ``"[ErrorClass] sentence"``;
:func:`error_from_text` turns it back into that hammr error on the client.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from hammr import errors
from hammr.backend import (
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    ObjectDescription,
    Reachability,
    RobotState,
    TaskInfo,
)

__all__ = [
    "capabilities_from",
    "error_from_text",
    "error_text",
    "geometry_from",
    "gripper_from",
    "move_from",
    "plain",
    "reachability_from",
    "state_from",
    "task_from",
]


def plain(value: Any) -> Any:
    """``value`` as JSON data (dataclasses, numpy arrays and scalars, tuples converted)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    return value


# ------------------------------------------------------------------------ errors
_CLASSES: dict[str, type[errors.HammrError]] = {
    name: getattr(errors, name) for name in errors.__all__
}
_TAGGED = re.compile(r"\[(\w+)\] (.*)", re.S)


def error_text(exc: BaseException) -> str:
    """``"[ErrorClass] message"`` for a tool error (hammr errors keep their class name)."""
    name = next((c.__name__ for c in type(exc).__mro__ if c.__name__ in _CLASSES), "HammrError")
    return f"[{name}] {exc}"


def error_from_text(text: str) -> errors.HammrError:
    """The hammr error a tool error's text names (BackendError when it names none)."""
    found = _TAGGED.search(text)
    if found is None:
        return errors.BackendError(f"The MCP server reported: {text}")
    cls = _CLASSES.get(found.group(1), errors.BackendError)
    return cls(found.group(2))


# ----------------------------------------------------------------- from JSON
def task_from(data: Mapping[str, Any]) -> TaskInfo:
    """TaskInfo from its JSON."""
    return TaskInfo(
        name=str(data["name"]),
        variation=int(data["variation"]),
        num_variations=int(data["num_variations"]),
        parameters=dict(data.get("parameters") or {}),
        descriptions=tuple(data.get("descriptions") or ()),
        seed=data.get("seed"),
        objects=tuple(
            ObjectDescription(
                name=o["name"],
                kind=o["kind"],
                color=o.get("color"),
                size=None if o.get("size") is None else tuple(o["size"]),
                count=int(o.get("count", 1)),
            )
            for o in data.get("objects") or ()
        ),
    )


def move_from(data: Mapping[str, Any]) -> MoveResult:
    """MoveResult from its JSON."""
    return MoveResult(
        success=bool(data["success"]),
        position=np.asarray(data["position"], dtype=float),
        error=float(data["error"]),
        steps=int(data["steps"]),
        sim_time=float(data["sim_time"]),
        reason=data.get("reason"),
        blocked=bool(data.get("blocked", False)),
        stopped=bool(data.get("stopped", False)),
    )


def gripper_from(data: Mapping[str, Any]) -> GripperResult:
    """GripperResult from its JSON."""
    return GripperResult(
        action="open" if data["action"] == "open" else "close",
        opening=float(data["opening"]),
        holding=bool(data["holding"]),
        steps=int(data.get("steps", 0)),
        sim_time=float(data.get("sim_time", 0.0)),
    )


def state_from(data: Mapping[str, Any]) -> RobotState:
    """RobotState from its JSON."""
    return RobotState(
        tool_position=np.asarray(data["tool_position"], dtype=float),
        tool_rotation=np.asarray(data["tool_rotation"], dtype=float),
        tool_yaw=float(data["tool_yaw"]),
        joint_positions=np.asarray(data["joint_positions"], dtype=float),
        gripper_opening=float(data["gripper_opening"]),
        holding=bool(data["holding"]),
        time=float(data.get("time", 0.0)),
    )


def geometry_from(data: Mapping[str, Any]) -> GripperGeometry:
    """GripperGeometry from its JSON."""
    return GripperGeometry(
        **{f.name: float(data[f.name]) for f in dataclasses.fields(GripperGeometry)}
    )


def capabilities_from(data: Mapping[str, Any]) -> Capabilities:
    """Capabilities from its JSON."""
    yaw = data.get("yaw_range")
    return Capabilities(
        approach="any" if data.get("approach") == "any" else "down",
        max_tilt=float(data.get("max_tilt", 0.0)),
        yaw_range=None if yaw is None else (float(yaw[0]), float(yaw[1])),
        default_speed=float(data["default_speed"]),
        max_speed=float(data["max_speed"]),
        position_tolerance=float(data["position_tolerance"]),
    )


def reachability_from(data: Mapping[str, Any]) -> Reachability:
    """Reachability from its JSON."""
    return Reachability(bool(data["reachable"]), data.get("reason"), data.get("assist"))
