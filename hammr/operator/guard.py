"""StopGuard: the backend an operator core's agents drive, which honours the operator's stop.

A stop halts the move in progress (the backend's own ``stop``) and sets a flag that this
wrapper checks before every later move and gripper action of the same execution, so a plan cut
short by the operator never resumes at its next step. It offers the RobotBackend protocol's
members only (the others forwarded by :class:`~hammr.backend_view.ForwardingBackend`): nothing
of a simulator's evaluation interface passes through.
"""

from __future__ import annotations

import threading

import numpy as np
from numpy.typing import NDArray

from hammr.backend import GripperResult, MoveResult, RobotBackend
from hammr.backend_view import ForwardingBackend
from hammr.errors import MotionError

__all__ = ["StopGuard"]

STOPPED = "stopped by the operator"


class StopGuard(ForwardingBackend):
    """A RobotBackend that refuses motion while ``stopped`` is set.

    Args:
        backend: the robot.
        stopped: the operator's stop flag.
    """

    def __init__(self, backend: RobotBackend, stopped: threading.Event) -> None:
        self._backend = backend
        self._stopped = stopped

    def _forwarded(self) -> RobotBackend:
        return self._backend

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

    def control_gripper(self, action: str) -> GripperResult:
        """Actuate the gripper unless the operator stopped (then report it as it is)."""
        if self._stopped.is_set():
            raise MotionError(f"The gripper did not {action}: {STOPPED}.")
        return self._backend.control_gripper(action)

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
