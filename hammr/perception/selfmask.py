"""The robot's own body, removed from what perception sees (a robot self-filter).

When the backend renders or measures it, ``Observation.robot_mask`` says which pixels show the
robot; they are used as given, widened by a pixel or two (edge pixels mix robot and scene).
Without a mask, the pixels whose points lie on the hand are taken from the reported tool pose
and the gripper's geometry (:class:`ToolPose`): a box for the hand behind the palm and one box
per finger at the measured opening, each with a small margin. Between the fingers and below
the fingertips nothing is removed, so an object under, between or touching the fingers stays
in view. Base frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.backend import GripperGeometry, Observation, RobotState
from hammr.perception.framecache import memo

__all__ = ["ToolPose", "robot_pixels"]

FloatArray = NDArray[np.float64]

_GENERIC_GRIPPER = GripperGeometry(
    max_opening=0.1,
    finger_width=0.03,
    finger_depth=0.025,
    tip_offset=0.01,
    hand_half_length=0.12,
    hand_half_width=0.05,
    hand_clearance=0.05,
)
"""A generous two-finger hand, used when the backend declares no gripper geometry."""


@dataclass(frozen=True, eq=False)
class ToolPose:
    """Where the hand is, to remove it from views that carry no robot mask (base frame, m).

    Attributes:
        position: ``(3,)`` tool centre point.
        rotation: ``(3, 3)`` tool axes as columns (x: finger opening, z: approach).
        opening: measured distance between the finger pads.
        gripper: the gripper's geometry (the backend's :attr:`RobotBackend.gripper`).
        margin: added around every part of the hand.
        reach: how far behind the palm the wrist and arm are removed too.
    """

    position: FloatArray
    rotation: FloatArray
    opening: float
    gripper: GripperGeometry = _GENERIC_GRIPPER
    margin: float = 0.008
    reach: float = 0.25

    @classmethod
    def from_state(cls, state: RobotState, gripper: GripperGeometry | None = None) -> ToolPose:
        """The tool pose of a measured robot state and (when known) the gripper geometry."""
        return cls(
            position=np.asarray(state.tool_position, dtype=np.float64),
            rotation=np.asarray(state.tool_rotation, dtype=np.float64),
            opening=float(state.gripper_opening),
            gripper=gripper if gripper is not None else _GENERIC_GRIPPER,
        )

    def contains(self, points: NDArray[np.floating]) -> NDArray[np.bool_]:
        """``(...)`` which of ``points (..., 3)`` lie on the hand or fingers (NaN: False)."""
        p = np.asarray(points, dtype=np.float64)
        q = (p - self.position) @ self.rotation  # tool coordinates
        g, m = self.gripper, self.margin
        x, y, z = np.abs(q[..., 0]), np.abs(q[..., 1]), q[..., 2]
        with np.errstate(invalid="ignore"):
            hand = (
                (z <= -g.hand_clearance + m)
                & (z >= -g.hand_clearance - self.reach)
                & (x <= g.hand_half_length + m)
                & (y <= g.hand_half_width + m)
            )
            half = self.opening / 2.0
            fingers = (
                (z >= -g.hand_clearance - m)
                & (z <= g.tip_offset + m)
                & (x >= half - m / 4)
                & (x <= half + g.finger_depth + m)
                & (y <= g.finger_width / 2 + m)
            )
            return np.asarray(hand | fingers)


def robot_pixels(
    observation: Observation, tool: ToolPose | None = None, *, grow: int = 2
) -> NDArray[np.bool_]:
    """``(H, W)`` pixels that show the robot: the observation's mask, else the tool region.

    ``grow`` widens the mask by that many pixels. With neither a mask nor a tool pose,
    nothing is removed (all False). Computed once per observation and arguments
    (:mod:`hammr.perception.framecache`); the caller gets its own copy.
    """
    h, w = observation.rgb.shape[:2]
    has_mask = observation.robot_mask is not None and observation.robot_mask.shape == (h, w)
    if not has_mask and tool is None:
        return np.zeros((h, w), dtype=bool)
    key = ("robot_pixels", None if has_mask else _tool_key(tool), int(grow))
    return memo(observation, key, lambda: _robot_pixels(observation, tool, grow)).copy()


def _tool_key(tool: ToolPose | None) -> tuple[object, ...]:
    if tool is None:
        return ()
    return (
        np.asarray(tool.position, np.float64).tobytes(),
        np.asarray(tool.rotation, np.float64).tobytes(),
        float(tool.opening),
        tool.gripper,
        float(tool.margin),
        float(tool.reach),
    )


def _robot_pixels(observation: Observation, tool: ToolPose | None, grow: int) -> NDArray[np.bool_]:
    h, w = observation.rgb.shape[:2]
    if observation.robot_mask is not None and observation.robot_mask.shape == (h, w):
        mask = np.asarray(observation.robot_mask, dtype=bool)
    elif tool is not None:
        mask = tool.contains(observation.points)
    else:  # pragma: no cover - robot_pixels returns before
        mask = np.zeros((h, w), dtype=bool)
    if grow > 0 and mask.any():
        kernel = np.ones((2 * grow + 1, 2 * grow + 1), np.uint8)
        mask = cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)
    return mask
