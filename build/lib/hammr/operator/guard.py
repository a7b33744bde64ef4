"""StopGuard: the backend an operator core's agents drive, which honours the operator's stop.

A stop halts the move in progress (the backend's own ``stop``) and sets a flag that this
wrapper checks before every later move and gripper action of the same execution, so a plan cut
short by the operator never resumes at its next step. It offers the RobotBackend protocol's
members only: nothing of a simulator's evaluation interface passes through.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from hammr.backend import (
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    Observation,
    Reachability,
    RobotBackend,
    RobotState,
    TaskInfo,
)
from hammr.errors import MotionError

__all__ = ["StopGuard"]

STOPPED = "stopped by the operator"


class StopGuard:
    """A RobotBackend that refuses motion while ``stopped`` is set.

    Args:
        backend: the robot.
        stopped: the operator's stop flag.
    """

    def __init__(self, backend: RobotBackend, stopped: threading.Event) -> None:
        self._backend = backend
        self._stopped = stopped

    @property
    def protocol_version(self) -> int:
        """The wrapped backend's protocol version."""
        return self._backend.protocol_version

    @property
    def gripper(self) -> GripperGeometry:
        """The wrapped backend's gripper geometry."""
        return self._backend.gripper

    @property
    def capabilities(self) -> Capabilities:
        """The wrapped backend's capabilities."""
        return self._backend.capabilities

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        """The wrapped backend's task variations."""
        return self._backend.task_variations(name)

    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Load a task on the wrapped backend."""
        return self._backend.load_task(name, seed=seed, variation=variation)

    def cameras(self) -> tuple[str, ...]:
        """The wrapped backend's cameras."""
        return self._backend.cameras()

    def get_camera_observation(self, camera: str) -> Observation:
        """One camera frame from the wrapped backend."""
        return self._backend.get_camera_observation(camera)

    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """Move, unless the operator stopped; a stop during the move marks it stopped."""
        if self._stopped.is_set():
            return self._refused()
        result = self._backend.move_to_position(position, yaw=yaw, speed=speed, approach=approach)
        if self._stopped.is_set() and not result.stopped:
            return MoveResult(
                success=False,
                position=result.position,
                error=result.error,
                steps=result.steps,
                sim_time=result.sim_time,
                reason=STOPPED,
                blocked=result.blocked,
                stopped=True,
            )
        return result

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """The wrapped backend's reachability answer."""
        return self._backend.reachable(position, yaw=yaw, approach=approach)

    def control_gripper(self, action: str) -> GripperResult:
        """Actuate the gripper unless the operator stopped (then report it as it is)."""
        if self._stopped.is_set():
            raise MotionError(f"The gripper did not {action}: {STOPPED}.")
        return self._backend.control_gripper(action)

    def get_state(self) -> RobotState:
        """The wrapped backend's measured state."""
        return self._backend.get_state()

    def stop(self) -> None:
        """Set the stop flag and halt the wrapped backend."""
        self._stopped.set()
        self._backend.stop()

    def _refused(self) -> MoveResult:
        state = self._backend.get_state()
        return MoveResult(
            success=False,
            position=np.asarray(state.tool_position, dtype=float),
            error=0.0,
            steps=0,
            sim_time=0.0,
            reason=STOPPED,
            stopped=True,
        )
