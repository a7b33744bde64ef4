"""ProtocolView: a robot backend with the RobotBackend protocol's members and nothing else.

:class:`ForwardingBackend` is the one place the protocol is forwarded member by member: the
wrappers (this view, the operator's :class:`~hammr.operator.guard.StopGuard`, the version-1
:class:`~hammr.backend_compat.VersionOneAdapter`) derive from it and override only what they
change.

``run()`` hands its agents this view, so a simulator's evaluation interface (its ground truth,
its scorer, its MuJoCo model and data) never reaches them, whatever backend object the caller
passed. Every call is forwarded unchanged: frames, units and errors are the backend's own.
"""

from __future__ import annotations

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

__all__ = ["ForwardingBackend", "ProtocolView"]


class ForwardingBackend:
    """The RobotBackend protocol (version 2), every member forwarded unchanged to the backend
    :meth:`_forwarded` returns; a subclass overrides the members it changes."""

    __slots__ = ()

    def _forwarded(self) -> RobotBackend:
        """The backend the members go to."""
        raise NotImplementedError

    @property
    def protocol_version(self) -> int:
        """The backend's protocol version."""
        return self._forwarded().protocol_version

    @property
    def gripper(self) -> GripperGeometry:
        """The backend's gripper geometry (m)."""
        return self._forwarded().gripper

    @property
    def capabilities(self) -> Capabilities:
        """The backend's capabilities."""
        return self._forwarded().capabilities

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        """The parameters of each variation of task ``name``."""
        return self._forwarded().task_variations(name)

    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Prepare or describe an episode of task ``name``."""
        return self._forwarded().load_task(name, seed=seed, variation=variation)

    def cameras(self) -> tuple[str, ...]:
        """The backend's camera names."""
        return tuple(self._forwarded().cameras())

    def get_camera_observation(self, camera: str) -> Observation:
        """One camera frame (base frame, m)."""
        return self._forwarded().get_camera_observation(camera)

    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """Move the tool centre point to ``position`` (base frame, m)."""
        return self._forwarded().move_to_position(position, yaw=yaw, speed=speed, approach=approach)

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """Whether the tool can take this pose (moving nothing)."""
        return self._forwarded().reachable(position, yaw=yaw, approach=approach)

    def control_gripper(self, action: str) -> GripperResult:
        """Open or close the gripper."""
        return self._forwarded().control_gripper(action)

    def get_state(self) -> RobotState:
        """The robot's measured state."""
        return self._forwarded().get_state()

    def stop(self) -> None:
        """Halt any motion at once."""
        self._forwarded().stop()


class ProtocolView(ForwardingBackend):
    """Forwards the RobotBackend protocol (version 2) to ``backend``, and only that."""

    __slots__ = ("__backend",)

    def __init__(self, backend: RobotBackend) -> None:
        self.__backend: RobotBackend = backend

    def _forwarded(self) -> RobotBackend:
        return self.__backend
