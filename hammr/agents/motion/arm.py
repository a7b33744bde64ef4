"""What every part of the motion agent shares: the robot it drives (through the drive, its one
way to the robot's motion), the robot's hand and capabilities, the speeds, the audit log and the
action callback.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.drive import _Drive
from hammr.agents.motion.results import ActionRecord
from hammr.agents.motion.state import _Run
from hammr.audit import AuditLog
from hammr.backend import (
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    RobotBackend,
    RobotState,
)
from hammr.plan import Step


class Arm:
    """The robot as the motion agent's parts use it.

    Args:
        backend: the robot, protocol version 2 (:func:`hammr.backend_compat.adapt` made it).
        hand: the gripper's geometry (m); ``capabilities``: what the robot can do.
        audit: where records go, or ``None``.
        speed: tool speed of free moves (m/s); ``None``: the backend's default.
        slow: tool speed of descents, presses and placements (m/s).
        after_action: called with each robot action's :class:`ActionRecord`, or ``None``.
    """

    def __init__(
        self,
        backend: RobotBackend,
        *,
        hand: GripperGeometry,
        capabilities: Capabilities,
        audit: AuditLog | None,
        speed: float | None,
        slow: float,
        after_action: Callable[[ActionRecord], object] | None,
    ) -> None:
        self.backend = backend
        self.hand = hand
        self.capabilities = capabilities
        self.tip = float(hand.tip_offset)
        self.speed = speed
        self.slow = slow
        self.drive = _Drive(backend)  # the one way to the robot's motion
        self._audit = audit
        self._after_action = after_action

    def resolved(self, speed: float | None) -> float:
        """The tool speed a move will be commanded with, m/s."""
        if speed is not None:
            return float(speed)
        if self.speed is not None:
            return float(self.speed)
        caps = getattr(self.backend, "capabilities", None)
        return float(
            caps.default_speed if isinstance(caps, Capabilities) else Capabilities().default_speed
        )

    def state(self) -> RobotState:
        """The robot's measured state, checked (a malformed one is a fault)."""
        return self.drive.state()

    def here(self, run: _Run) -> NDArray[np.float64]:
        """Where the tool is (base frame, m): measured, or while grounding where it would be."""
        if run.virtual is not None:
            return np.array(run.virtual, dtype=float)
        return np.array(self.state().tool_position, dtype=float)

    def acted(self, step: Step, result: MoveResult | GripperResult) -> None:
        """Tell ``after_action`` of one robot action of ``step`` (a copy of its result)."""
        if self._after_action is not None:
            if isinstance(result, MoveResult):  # a copy: the callback holds nothing of ours
                result = dataclasses.replace(result, position=np.array(result.position))
            self._after_action(ActionRecord(step.index, step.primitive, result))

    def log(self, event: str, **data: Any) -> None:
        """Record ``event`` in the audit log, if there is one."""
        if self._audit is not None:
            self._audit.record(event, **data)
