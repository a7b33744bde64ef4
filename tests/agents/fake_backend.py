"""A scripted RobotBackend for agent tests: no physics, every call recorded."""

from __future__ import annotations

import math

import numpy as np

from hammr.backend import GripperResult, MoveResult, Observation, RobotState, TaskInfo
from hammr.errors import InvalidInputError


class FakeBackend:
    """Moves succeed instantly unless ``fail_move`` names the 1-based move that fails."""

    tip_offset = 0.01

    def __init__(self, *, fail_move: int | None = None, holds: bool = True) -> None:
        self.calls: list[tuple[str, object]] = []
        self.position = np.array([0.4, 0.0, 0.4])
        self.yaw = 0.0
        self.fail_move = fail_move
        self.holds = holds
        self.closed = False
        self.moves = 0

    def load_task(self, name, *, seed=None, variation=None):
        self.calls.append(("load_task", name))
        return TaskInfo(name, variation or 0, 1, {}, ("do it",), seed)

    def cameras(self) -> tuple[str, ...]:
        return ("front",)

    def get_camera_observation(self, camera: str = "front") -> Observation:
        self.calls.append(("observe", camera))
        h, w = 4, 4
        return Observation(
            camera,
            np.zeros((h, w, 3), np.uint8),
            np.ones((h, w), np.float32),
            np.zeros((h, w, 3), np.float32),
            np.eye(3),
            np.eye(4),
        )

    def move_to_position(self, position, *, yaw=None, speed=None):
        self.moves += 1
        target = np.asarray(position, dtype=float)
        self.calls.append(("move", (tuple(np.round(target, 4)), yaw)))
        if self.fail_move == self.moves:
            return MoveResult(False, self.position.copy(), 0.05, 10, 0.1, False, "blocked")
        self.position = target
        if yaw is not None:
            self.yaw = float(yaw)
        return MoveResult(True, target.copy(), 0.0, 10, 0.5, False)

    def control_gripper(self, action: str) -> GripperResult:
        if action not in ("open", "close"):
            raise InvalidInputError("action must be 'open' or 'close'")
        self.calls.append(("gripper", action))
        self.closed = action == "close"
        holding = self.closed and self.holds
        return GripperResult(
            action, 0.05 if holding else (0.0 if self.closed else 0.08), holding, False, 10, 0.2
        )  # type: ignore[arg-type]

    def get_state(self) -> RobotState:
        return RobotState(self.position.copy(), np.eye(3), self.yaw, np.zeros(7), 0.08, False)

    def task_success(self) -> bool:
        return False

    def motions(self) -> list[tuple[str, object]]:
        """Every call that moved something (arm or gripper)."""
        return [c for c in self.calls if c[0] in ("move", "gripper")]


def wrap_pi(angle: float) -> float:
    return (angle + math.pi / 2) % math.pi - math.pi / 2
