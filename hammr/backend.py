"""The RobotBackend protocol: the only surface through which agents touch a robot.

Frames and units, everywhere in this module:

* every position, pose and point cloud is in the **robot base frame** (x forward, y left, z up),
  in metres; angles are in radians;
* camera frames follow the OpenCV convention (x right, y down, z along the optical axis), so a
  pixel ``(u, v)`` with depth ``d`` is ``p_camera = d * K^-1 @ [u, v, 1]`` and
  ``p_base = T_base_camera @ [p_camera, 1]``;
* ``yaw`` of the tool is its rotation about base +z of the finger-opening axis, measured from
  base +x; the tool always points straight down.

Ground truth (object poses, task internals) is deliberately absent: a simulator may expose it
through a separate evaluation interface, never through this protocol.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "GRIPPER_ACTIONS",
    "GripperAction",
    "GripperResult",
    "MoveResult",
    "Observation",
    "RobotBackend",
    "RobotState",
    "TaskInfo",
]

GripperAction = Literal["open", "close"]
GRIPPER_ACTIONS: tuple[str, ...] = ("open", "close")


@dataclass(frozen=True)
class TaskInfo:
    """What a loaded task is.

    Attributes:
        name: canonical task name, e.g. ``"pick_and_lift"``.
        variation: the variation index in ``[0, num_variations)``.
        num_variations: how many variations the task has.
        parameters: the variation's parameters, e.g. ``{"color": "red"}`` or
            ``{"color": "green", "num_blocks": 3}``.
        descriptions: natural-language instructions for this variation, several phrasings.
        seed: the seed the episode was laid out from (``None`` if none was given).
    """

    name: str
    variation: int
    num_variations: int
    parameters: Mapping[str, object]
    descriptions: tuple[str, ...]
    seed: int | None = None


@dataclass(frozen=True, eq=False)
class Observation:
    """One camera frame.

    Attributes:
        camera: camera name, e.g. ``"front"``.
        rgb: ``(H, W, 3)`` uint8 colour image.
        depth: ``(H, W)`` float32 depth along the optical axis in metres; ``0.0`` where the
            ray hit nothing.
        points: ``(H, W, 3)`` float32 point cloud in the robot base frame, metres; ``NaN``
            where depth is invalid.
        intrinsics: ``(3, 3)`` pinhole matrix ``K`` (pixels).
        T_base_camera: ``(4, 4)`` camera-to-base transform (OpenCV camera axes).
    """

    camera: str
    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    points: NDArray[np.float32]
    intrinsics: NDArray[np.float64]
    T_base_camera: NDArray[np.float64]

    @property
    def height(self) -> int:
        """Image height in pixels."""
        return int(self.rgb.shape[0])

    @property
    def width(self) -> int:
        """Image width in pixels."""
        return int(self.rgb.shape[1])

    @property
    def valid(self) -> NDArray[np.bool_]:
        """``(H, W)`` mask of pixels with a valid depth."""
        return np.asarray(self.depth > 0.0)


@dataclass(frozen=True, eq=False)
class MoveResult:
    """Outcome of :meth:`RobotBackend.move_to_position`.

    Attributes:
        success: the tool reached the target within the backend's tolerance.
        position: ``(3,)`` final tool-centre-point position, base frame, metres.
        error: distance between final and commanded position, metres.
        steps: physics (or controller) steps taken.
        sim_time: simulated (or real) seconds taken.
        task_completed: the loaded task reports success after the move.
        reason: why the move failed, ``None`` on success.
    """

    success: bool
    position: NDArray[np.float64]
    error: float
    steps: int
    sim_time: float
    task_completed: bool
    reason: str | None = None


@dataclass(frozen=True)
class GripperResult:
    """Outcome of :meth:`RobotBackend.control_gripper`.

    Attributes:
        action: the action carried out, ``"open"`` or ``"close"``.
        opening: measured distance between the finger pads, metres.
        holding: an object is held between the fingers (measured, not commanded).
        task_completed: the loaded task reports success after the action.
        steps: physics steps taken; ``sim_time``: simulated seconds taken.
    """

    action: GripperAction
    opening: float
    holding: bool
    task_completed: bool
    steps: int = 0
    sim_time: float = 0.0


@dataclass(frozen=True, eq=False)
class RobotState:
    """Measured state of the robot.

    Attributes:
        tool_position: ``(3,)`` tool-centre-point position, base frame, metres.
        tool_rotation: ``(3, 3)`` tool orientation in the base frame.
        tool_yaw: yaw of the finger-opening axis about base +z, radians.
        joint_positions: arm joint angles, radians.
        gripper_opening: distance between the finger pads, metres.
        holding: an object is held between the fingers.
    """

    tool_position: NDArray[np.float64]
    tool_rotation: NDArray[np.float64]
    tool_yaw: float
    joint_positions: NDArray[np.float64]
    gripper_opening: float
    holding: bool
    extras: Mapping[str, object] = field(default_factory=dict)


@runtime_checkable
class RobotBackend(Protocol):
    """What any robot must offer to be driven by hammr's agents.

    All positions are in the robot base frame in metres, angles in radians. Invalid input
    raises :class:`hammr.errors.InvalidInputError` (or its subclass ``WorkspaceError``);
    calls that need a task before :meth:`load_task` raise :class:`hammr.errors.BackendError`.
    """

    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Reset the world to a new episode of task ``name`` and return what it is."""
        ...

    @property
    def tip_offset(self) -> float:
        """How far the lowest point of the closed fingers lies below the tool centre point, m.

        Used to press things with the fingertips; the tool centre point itself is where a
        grasp closes (between the finger pads).
        """
        ...

    def cameras(self) -> tuple[str, ...]:
        """Names of the cameras :meth:`get_camera_observation` accepts."""
        ...

    def get_camera_observation(self, camera: str = "front") -> Observation:
        """Capture RGB, depth and a base-frame point cloud from one camera."""
        ...

    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
    ) -> MoveResult:
        """Move the tool centre point in a straight line to ``position`` (base frame, m).

        ``yaw`` (rad) sets the tool's rotation about base +z; ``None`` keeps the current yaw.
        ``speed`` (m/s) bounds the Cartesian speed; ``None`` uses the backend's default.
        """
        ...

    def control_gripper(self, action: str) -> GripperResult:
        """Open or close the gripper; ``action`` must be exactly ``"open"`` or ``"close"``."""
        ...

    def get_state(self) -> RobotState:
        """Measured state of the robot."""
        ...

    def task_success(self) -> bool:
        """Whether the loaded task's success condition holds now."""
        ...
