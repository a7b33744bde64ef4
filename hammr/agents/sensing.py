"""SensingAgent: load the task and capture every camera (RGB, depth, point cloud, K, pose)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from hammr.backend import Observation, RobotBackend, TaskInfo
from hammr.backend_checks import checked_observation
from hammr.errors import BackendError, InvalidInputError

__all__ = ["DEFAULT_CAMERAS", "SensingAgent", "SensingResult"]

DEFAULT_CAMERAS: tuple[str, ...] = ("front", "overhead", "wrist")
"""Cameras captured when the backend has them (fused by perception, which matters when blocks
hide each other from one viewpoint)."""


@dataclass(frozen=True, eq=False)
class SensingResult:
    """What the Sensing agent saw: the task and one observation per camera (base frame)."""

    task: TaskInfo | None
    observations: tuple[Observation, ...]

    def observation(self, camera: str) -> Observation:
        """The observation of ``camera``; InvalidInputError if it was not captured."""
        for obs in self.observations:
            if obs.camera == camera:
                return obs
        have = ", ".join(o.camera for o in self.observations)
        raise InvalidInputError(f"No observation from camera {camera!r}; captured: {have}.")


class SensingAgent:
    """Loads tasks and captures observations through a :class:`RobotBackend`.

    Args:
        backend: the robot.
        cameras: cameras to capture; those the backend lacks are skipped, but at least one
            must exist. ``None`` captures :data:`DEFAULT_CAMERAS` where present, and every
            camera of the backend when it has none of those names (a robot of its own).
    """

    def __init__(self, backend: RobotBackend, cameras: Sequence[str] | None = None) -> None:
        self._backend = backend
        self._all_if_none = cameras is None
        wanted = tuple(cameras) if cameras is not None else DEFAULT_CAMERAS
        if not wanted or not all(isinstance(c, str) for c in wanted):
            raise InvalidInputError("cameras must be a non-empty sequence of camera names.")
        self._wanted = wanted

    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Reset the backend to a new episode of task ``name``."""
        return self._backend.load_task(name, seed=seed, variation=variation)

    def cameras(self) -> tuple[str, ...]:
        """The cameras this agent captures (the wanted ones the backend has)."""
        available = set(self._backend.cameras())
        chosen = tuple(c for c in self._wanted if c in available)
        if not chosen and self._all_if_none:
            chosen = tuple(self._backend.cameras())
        if not chosen:
            raise InvalidInputError(
                f"None of the cameras {list(self._wanted)} exists; the backend has "
                f"{sorted(available)}."
            )
        return chosen

    def capture(self, task: TaskInfo | None = None) -> SensingResult:
        """Capture every chosen camera now.

        Raises:
            InvalidInputError: none of the cameras asked for exists.
            BackendError: the backend refused a camera it lists, or returned a frame that is
                no well-formed :class:`Observation` of that camera
                (:func:`hammr.backend_checks.checked_observation`): the backend's fault,
                never the caller's.
        """
        observations = tuple(self._observe(c) for c in self.cameras())
        return SensingResult(task=task, observations=observations)

    def _observe(self, camera: str) -> Observation:
        try:
            obs = self._backend.get_camera_observation(camera)
        except InvalidInputError as exc:  # a camera the backend itself listed
            raise BackendError(
                f"The robot backend lists camera {camera!r} but refused to capture it: {exc}"
            ) from exc
        return checked_observation(obs, camera)

    def sense(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> SensingResult:
        """Load task ``name`` and capture every chosen camera."""
        return self.capture(self.load_task(name, seed=seed, variation=variation))
