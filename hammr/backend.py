"""The RobotBackend protocol (version 2): the only surface through which agents touch a robot.

Frames and units, everywhere in this module:

* every position, pose and point cloud is in the **robot base frame** (x forward, y left, z up),
  in metres; angles are in radians; speeds in metres per second;
* camera frames follow the OpenCV convention (x right, y down, z along the optical axis), so a
  pixel ``(u, v)`` with depth ``d`` is ``p_camera = d * K^-1 @ [u, v, 1]`` and
  ``p_base = T_base_camera @ [p_camera, 1]``; pixel ``(0, 0)`` is the *centre* of the top-left
  pixel, so a centred principal point is ``((W - 1) / 2, (H - 1) / 2)``;
* the tool frame: its z axis is the **approach direction** (from the wrist towards the
  fingertips), its x axis the **finger-opening axis**. ``yaw`` is the rotation about base +z of
  the finger-opening axis, measured from base +x. A two-finger gripper is symmetric, so a
  backend may execute ``yaw + pi`` in place of ``yaw``.

What a robot *is* (its gripper, what orientations and wrist yaws it can take, how fast it
moves) is declared by the backend (:attr:`RobotBackend.gripper`,
:attr:`RobotBackend.capabilities`), never assumed by hammr.

Scoring is not part of this protocol. Whether a task is solved is known only to an evaluation
(a simulator's ground truth, a person's judgement); it goes through :class:`Scorer`, which the
evaluation holds and the agents never receive.

``load_task`` never moves a real arm: it prepares (a simulator) or describes (a real cell) the
scene. Sensing and perception move nothing, so hammr may sense and perceive before approval.

Old (version 1) backends are wrapped by :func:`hammr.backend_compat.adapt`, which fills the
members they lack with safe values; see docs/backends.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DOWN",
    "GRIPPER_ACTIONS",
    "PROTOCOL_VERSION",
    "Capabilities",
    "GripperAction",
    "GripperGeometry",
    "GripperResult",
    "MoveResult",
    "ObjectDescription",
    "Observation",
    "Reachability",
    "RobotBackend",
    "RobotState",
    "Scorer",
    "TaskInfo",
]

PROTOCOL_VERSION = 2
"""The version of this protocol; a backend states the one it speaks as ``protocol_version``."""

GripperAction = Literal["open", "close"]
GRIPPER_ACTIONS: tuple[str, ...] = ("open", "close")

DOWN: tuple[float, float, float] = (0.0, 0.0, -1.0)
"""The default approach direction: the tool pointing straight down (base frame, unit vector)."""


@dataclass(frozen=True)
class ObjectDescription:
    """What a task description says about one object (nominal, never the randomised actual).

    Attributes:
        name: the object as a task names it, e.g. ``"red cube"``, ``"bin"``.
        kind: its shape class: ``"cube"``, ``"sphere"``, ``"button"``, ``"container"``,
            ``"plate"``, ``"item"`` or another word the backend documents.
        color: a colour name of hammr's vocabulary, or ``None`` when it has none.
        size: nominal full extents ``(x, y, z)`` in metres, or ``None`` when unknown.
        count: how many such objects the scene holds.
    """

    name: str
    kind: str
    color: str | None = None
    size: tuple[float, float, float] | None = None
    count: int = 1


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
        objects: nominal descriptions of the objects in the scene (may be empty).
    """

    name: str
    variation: int
    num_variations: int
    parameters: Mapping[str, object]
    descriptions: tuple[str, ...]
    seed: int | None = None
    objects: tuple[ObjectDescription, ...] = ()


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
        intrinsics: ``(3, 3)`` pinhole matrix ``K`` (pixels; pixel centres at integers).
        T_base_camera: ``(4, 4)`` camera-to-base transform (OpenCV camera axes).
        robot_mask: ``(H, W)`` bool, ``True`` where the pixel shows the robot itself, or
            ``None`` when the backend cannot tell (perception then removes the region around
            the reported tool pose).
    """

    camera: str
    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    points: NDArray[np.float32]
    intrinsics: NDArray[np.float64]
    T_base_camera: NDArray[np.float64]
    robot_mask: NDArray[np.bool_] | None = None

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


@dataclass(frozen=True)
class GripperGeometry:
    """A two-finger gripper's geometry (metres, tool frame).

    Attributes:
        max_opening: distance between the finger pads when fully open.
        finger_width: a finger's extent across the closing axis.
        finger_depth: a finger's thickness along the closing axis.
        tip_offset: how far the fingertips reach beyond the tool centre point along the
            approach axis (the tool centre point is where a grasp closes, between the pads).
        hand_half_length: half the hand's extent along the closing axis.
        hand_half_width: half the hand's extent across the closing axis.
        hand_clearance: distance along the approach axis from the tool centre point back to
            the hand's underside (the palm).
    """

    max_opening: float
    finger_width: float
    finger_depth: float
    tip_offset: float
    hand_half_length: float
    hand_half_width: float
    hand_clearance: float


@dataclass(frozen=True)
class Capabilities:
    """What a robot can do (declared by the backend, read by the agents).

    Attributes:
        approach: ``"down"`` when the tool can only point straight down (any other
            ``approach`` is refused with InvalidInputError), ``"any"`` when it takes tilted
            approach directions.
        max_tilt: largest angle between the approach direction and straight down, radians
            (``0.0`` for ``approach="down"``).
        yaw_range: ``(low, high)`` tool yaws the wrist can take, radians, or ``None`` when
            the wrist has no yaw control (a fixed wrist: ``yaw`` must be ``None``).
        default_speed: the tool speed of a move given ``speed=None``, m/s.
        max_speed: the highest tool speed a move accepts, m/s.
        position_tolerance: a move succeeds when the tool ends within this distance of the
            goal, m.
    """

    approach: Literal["down", "any"] = "down"
    max_tilt: float = 0.0
    yaw_range: tuple[float, float] | None = (-np.pi, np.pi)
    default_speed: float = 0.3
    max_speed: float = 1.0
    position_tolerance: float = 0.005


@dataclass(frozen=True, eq=False)
class MoveResult:
    """Outcome of :meth:`RobotBackend.move_to_position`.

    Attributes:
        success: the tool reached the goal within ``Capabilities.position_tolerance``.
        position: ``(3,)`` final tool-centre-point position, base frame, metres.
        error: distance between final and commanded position, metres.
        steps: physics (or controller) steps taken.
        sim_time: simulated (or real) seconds taken.
        reason: why the move failed, ``None`` on success.
        blocked: the tool was stopped by contact before the goal (a press that bottomed out,
            a collision); the arm then holds where it stopped.
        stopped: the move was cut short by :meth:`RobotBackend.stop`.
    """

    success: bool
    position: NDArray[np.float64]
    error: float
    steps: int
    sim_time: float
    reason: str | None = None
    blocked: bool = False
    stopped: bool = False


@dataclass(frozen=True)
class GripperResult:
    """Outcome of :meth:`RobotBackend.control_gripper`.

    Attributes:
        action: the action carried out, ``"open"`` or ``"close"``.
        opening: measured distance between the finger pads, metres.
        holding: the fingers closed on something: they stopped short of fully closed while
            still pressing (as a real gripper reports it), measured, never the command.
        steps: physics steps taken; ``sim_time``: simulated seconds taken.
    """

    action: GripperAction
    opening: float
    holding: bool
    steps: int = 0
    sim_time: float = 0.0


@dataclass(frozen=True, eq=False)
class RobotState:
    """Measured state of the robot.

    Attributes:
        tool_position: ``(3,)`` tool-centre-point position, base frame, metres.
        tool_rotation: ``(3, 3)`` tool orientation in the base frame (columns: the tool's
            x = finger-opening axis, y, z = approach direction).
        tool_yaw: yaw of the finger-opening axis about base +z, radians.
        joint_positions: arm joint angles, radians.
        gripper_opening: distance between the finger pads, metres.
        holding: the fingers are closed on something (see :class:`GripperResult`).
        time: the backend's clock, seconds (simulated time in a simulator).
    """

    tool_position: NDArray[np.float64]
    tool_rotation: NDArray[np.float64]
    tool_yaw: float
    joint_positions: NDArray[np.float64]
    gripper_opening: float
    holding: bool
    time: float = 0.0


@dataclass(frozen=True)
class Reachability:
    """Answer of :meth:`RobotBackend.reachable`: can the tool take this pose, and why not.

    Attributes:
        reachable: the pose is within the arm's reach and joint limits.
        reason: why not (a sentence), ``None`` when reachable.
        assist: for a yes, what the move needs beyond following the straight line from the
            current posture (a phrase, e.g. ``"after swivelling the elbow with the tool held
            still"``); ``None`` when the plain line gets there, and for a no. A yes with an
            assist is still a move that goes; hammr prefers ways in that need none.
    """

    reachable: bool
    reason: str | None = None
    assist: str | None = None


@runtime_checkable
class RobotBackend(Protocol):
    """What any robot must offer to be driven by hammr's agents (protocol version 2).

    All positions are in the robot base frame in metres, angles in radians. Invalid input
    raises :class:`hammr.errors.InvalidInputError` (or its subclass ``WorkspaceError``) and
    leaves the robot as it was; calls that need a task before :meth:`load_task` raise
    :class:`hammr.errors.BackendError`.
    """

    @property
    def protocol_version(self) -> int:
        """The protocol version this backend speaks (:data:`PROTOCOL_VERSION`)."""
        ...

    @property
    def gripper(self) -> GripperGeometry:
        """The gripper's geometry, used for grasp selection and pressing."""
        ...

    @property
    def capabilities(self) -> Capabilities:
        """What orientations, wrist yaws and speeds the robot takes."""
        ...

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        """The parameters of each variation of task ``name`` (index = variation), moving
        nothing; an empty tuple when the backend does not enumerate them."""
        ...

    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Prepare (simulator) or describe (real cell) an episode of task ``name``.

        Never moves a real arm. ``name`` is one of hammr's canonical task names
        (``reach_target``, ``push_button``, ``pick_and_lift``, ``put_rubbish_in_bin``,
        ``stack_blocks``, ``place_on``); a backend that lacks it raises InvalidInputError.
        """
        ...

    def cameras(self) -> tuple[str, ...]:
        """Names of the cameras :meth:`get_camera_observation` accepts."""
        ...

    def get_camera_observation(self, camera: str) -> Observation:
        """Capture RGB, depth and a base-frame point cloud from one camera."""
        ...

    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """Move the tool centre point in a straight line to ``position`` (base frame, m).

        ``yaw`` (rad) sets the finger-opening axis's rotation about base +z (``yaw + pi``
        may be taken instead); ``None`` keeps the current yaw. ``speed`` (m/s) bounds the
        tool's Cartesian speed; ``None`` uses ``capabilities.default_speed``. ``approach`` is
        the tool's approach direction as a unit vector in the base frame (``None``:
        :data:`DOWN`); a backend whose ``capabilities.approach`` is ``"down"`` refuses any
        other with InvalidInputError. A move stopped by contact reports ``blocked``.
        """
        ...

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """Whether the tool can take this pose (moving nothing), and why not."""
        ...

    def control_gripper(self, action: str) -> GripperResult:
        """Open or close the gripper; ``action`` must be exactly ``"open"`` or ``"close"``."""
        ...

    def get_state(self) -> RobotState:
        """Measured state of the robot."""
        ...

    def stop(self) -> None:
        """Halt any motion at once and hold where the arm is; safe to call from another
        thread and when nothing moves. A move in progress returns with ``stopped=True``."""
        ...


@runtime_checkable
class Scorer(Protocol):
    """Judges whether the loaded task is solved (held by an evaluation, never by agents).

    Not part of :class:`RobotBackend`: a simulator offers one beside its backend (e.g.
    ``MujocoBackend.scorer``), a real cell may offer a person's judgement or none at all.
    :func:`hammr.pipeline.run` consults it after every robot action and once at the end, so
    a task solved for a moment (a button that springs back) still counts.
    """

    def task_success(self) -> bool:
        """Whether the loaded task's success condition holds now (moves nothing)."""
        ...
