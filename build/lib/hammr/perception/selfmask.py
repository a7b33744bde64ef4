"""The robot's own body, removed from what perception sees (a robot self-filter).

When the backend renders or measures it, ``Observation.robot_mask`` says which pixels show the
robot; they are used as given, widened by a pixel or two (edge pixels mix robot and scene).
Without a mask, the pixels whose points lie near the reported tool pose are taken as the hand:
a capsule along the tool's approach axis, from the fingertips back towards the wrist, as wide
as the hand (``ToolPose``). Points below the fingertips are never removed, so an object under
or between the fingers stays in view. Base frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation, RobotState

__all__ = ["ToolPose", "robot_pixels"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ToolPose:
    """Where the hand is, to remove it from views that carry no robot mask (base frame, m).

    Attributes:
        position: ``(3,)`` tool centre point.
        approach: ``(3,)`` unit approach direction (wrist to fingertips).
        tip_offset: how far the fingertips reach beyond the tool centre point.
        radius: half the hand's largest extent across the approach axis, plus a margin.
        length: how far back from the fingertips the hand and wrist reach.
    """

    position: FloatArray
    approach: FloatArray
    tip_offset: float = 0.01
    radius: float = 0.12
    length: float = 0.30

    @classmethod
    def from_state(
        cls, state: RobotState, *, tip_offset: float = 0.01, hand_radius: float = 0.11
    ) -> ToolPose:
        """The tool pose of a measured robot state (the approach axis is the rotation's z)."""
        rot = np.asarray(state.tool_rotation, dtype=np.float64)
        return cls(
            position=np.asarray(state.tool_position, dtype=np.float64),
            approach=rot[:, 2] / max(float(np.linalg.norm(rot[:, 2])), 1e-9),
            tip_offset=float(tip_offset),
            radius=float(hand_radius),
        )

    def contains(self, points: NDArray[np.floating]) -> NDArray[np.bool_]:
        """``(...)`` which of ``points (..., 3)`` lie in the hand's capsule (NaN: False)."""
        p = np.asarray(points, dtype=np.float64)
        tip = self.position + self.approach * self.tip_offset
        rel = p - tip
        along = -(rel @ self.approach)  # > 0 behind the fingertips, towards the wrist
        radial = np.linalg.norm(rel + along[..., None] * self.approach, axis=-1)
        with np.errstate(invalid="ignore"):
            return np.asarray((along >= 0.0) & (along <= self.length) & (radial <= self.radius))


def robot_pixels(
    observation: Observation, tool: ToolPose | None = None, *, grow: int = 2
) -> NDArray[np.bool_]:
    """``(H, W)`` pixels that show the robot: the observation's mask, else the tool region.

    ``grow`` widens the mask by that many pixels. With neither a mask nor a tool pose,
    nothing is removed (all False).
    """
    h, w = observation.rgb.shape[:2]
    if observation.robot_mask is not None and observation.robot_mask.shape == (h, w):
        mask = np.asarray(observation.robot_mask, dtype=bool)
    elif tool is not None:
        mask = tool.contains(observation.points)
    else:
        return np.zeros((h, w), dtype=bool)
    if grow > 0 and mask.any():
        kernel = np.ones((2 * grow + 1, 2 * grow + 1), np.uint8)
        mask = cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)
    return mask
