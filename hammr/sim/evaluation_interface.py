"""The simulator's evaluation interface: ground truth, scoring and the simulation itself.

What only the evaluation holds (and scripted oracles, which read ground truth): the task's
success check as a :class:`~hammr.backend.Scorer`, object poses and sizes as they actually are,
the MuJoCo model, data, world, controller and renderer of the loaded episode, and recordings of
a camera during moves (videos). No agent
receives any of it; agents get the :class:`~hammr.backend.RobotBackend` protocol, which
:class:`hammr.sim.backend.MujocoBackend` implements over this base.

Frames: ground truth is in the robot base frame (``p_base = p_world - ROBOT_BASE_POS``);
:attr:`EvaluationInterface.world`, ``controller``, ``model`` and ``data`` are in the world frame.
Metres and radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.backend import Scorer
from hammr.errors import BackendError, InvalidInputError
from hammr.sim import scene
from hammr.sim.arguments import real
from hammr.sim.cameras import CameraRig
from hammr.sim.controller import ArmController
from hammr.sim.episode import Episode, Recorder
from hammr.sim.tasks.base import Task
from hammr.sim.tasks.reach import LAYOUT_DRAWS
from hammr.sim.world import SimWorld

__all__ = ["EvaluationInterface", "GroundTruth", "ObjectTruth", "SimScorer"]


@dataclass(frozen=True, eq=False)
class ObjectTruth:
    """Ground truth of one layout object (robot base frame).

    Attributes:
        body: MJCF body name.
        kind: object kind (``"cube"``, ``"sphere"``, ...).
        color: RLBench colour name or ``None``.
        size: actual full extents of the bounding box in the body frame, m (randomised
            values in a randomised world).
        position: ``(3,)`` body origin, base frame, m.
        rotation: ``(3, 3)`` body orientation in the base frame.
        yaw: rotation of the body's x axis about base +z, rad.
        rgb: actual linear RGB of its main geom (a shade of ``color`` when randomised), or
            ``None`` when the task does not record it.
    """

    body: str
    kind: str
    color: str | None
    size: tuple[float, float, float]
    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    yaw: float
    rgb: tuple[float, float, float] | None = None


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """The simulator's evaluation view of an episode; never handed to agents.

    Attributes:
        task: canonical task name.
        variation: variation index.
        seed: the seed the episode was laid out from (drawn when none was given).
        objects: layout role -> ground truth of that object.
        info: the layout's task internals (world frame, as the task wrote them).
        success: whether the task's success condition holds now.
        layout_draws: how many layouts were drawn before this one was kept (1: the first
            RLBench-style draw was workable; see ``hammr.sim.tasks.reach``).
        randomized: whether the episode was laid out in the randomised world.
        look: the actual lights, surface colours, camera poses and sensor noise of the
            episode (:class:`hammr.sim.scene.SceneLook`; the nominal one when not randomised).
    """

    task: str
    variation: int
    seed: int
    objects: Mapping[str, ObjectTruth]
    info: Mapping[str, object]
    success: bool
    layout_draws: int = 1
    randomized: bool = False
    look: scene.SceneLook = scene.NOMINAL_LOOK


def _success(episode: Episode) -> bool:
    return bool(episode.task.success(episode.world, episode.layout))


class SimScorer:
    """The simulator's success check as a :class:`~hammr.backend.Scorer`: it judges the
    episode loaded in ``backend`` at the time it is asked."""

    def __init__(self, backend: EvaluationInterface) -> None:
        self._backend = backend

    def task_success(self) -> bool:
        """Whether the loaded task's success condition holds now."""
        return self._backend.task_success()


class EvaluationInterface:
    """The evaluation's view of a simulated backend's current episode (see the module).

    A base of :class:`~hammr.sim.backend.MujocoBackend`, which loads the episodes into
    ``_episode``; every member raises :class:`~hammr.errors.BackendError` while none is
    loaded.
    """

    _episode: Episode | None = None
    _recorder: Recorder | None = None

    def _require_episode(self, call: str) -> Episode:
        if self._episode is None:
            raise BackendError(f"{call} needs a task: call load_task(name) first.")
        return self._episode

    def task_success(self) -> bool:
        """Whether the loaded task's success condition holds now (ground truth; the
        :class:`~hammr.backend.Scorer` of this simulator, for evaluation only)."""
        return _success(self._require_episode("task_success"))

    @property
    def scorer(self) -> Scorer:
        """This simulator's :class:`~hammr.backend.Scorer` (for the evaluation, never for
        agents): it judges the episode loaded at the time it is asked."""
        return SimScorer(self)

    @property
    def loaded_task(self) -> Task:
        """The task of the current episode (its layout, success check and oracle). For
        evaluation only."""
        return self._require_episode("loaded_task").task

    @property
    def world(self) -> SimWorld:
        """The simulated world (world frame, ground truth). For evaluation only."""
        return self._require_episode("world").world

    @property
    def controller(self) -> ArmController:
        """The arm controller of the current episode (world frame). For evaluation only."""
        return self._require_episode("controller").controller

    @property
    def camera_rig(self) -> CameraRig:
        """The current episode's camera renderer (raises BackendError when rendering is off)."""
        rig = self._require_episode("camera_rig").rig
        if rig is None:
            raise BackendError("This backend renders nothing: create MujocoBackend(render=True).")
        return rig

    @property
    def model(self) -> mujoco.MjModel:
        """The current episode's MuJoCo model."""
        return self._require_episode("model").model

    @property
    def data(self) -> mujoco.MjData:
        """The current episode's MuJoCo data."""
        return self._require_episode("data").data

    def ground_truth(self) -> GroundTruth:
        """Task name, variation, seed, object poses (base frame), layout info and success."""
        episode = self._require_episode("ground_truth")
        objects = {}
        for role, obj in episode.layout.objects.items():
            rotation = episode.world.body_rotation(obj.body)
            objects[role] = ObjectTruth(
                body=obj.body,
                kind=obj.kind,
                color=obj.color,
                size=obj.size,
                position=episode.world.body_position(obj.body) - scene.ROBOT_BASE_POS,
                rotation=rotation,
                yaw=float(math.atan2(rotation[1, 0], rotation[0, 0])),
                rgb=obj.rgb,
            )
        return GroundTruth(
            task=episode.task.name,
            variation=episode.variation,
            seed=episode.seed,
            objects=objects,
            info=dict(episode.layout.info),
            success=_success(episode),
            layout_draws=int(episode.layout.info.get(LAYOUT_DRAWS, 1)),  # type: ignore[call-overload]
            randomized=episode.randomized,
            look=episode.look,
        )

    def start_recording(self, camera: str = "front", fps: float = 25.0) -> None:
        """Render ``camera`` every ``1/fps`` simulated seconds during moves, grips and waits.

        Frames are ``(H, W, 3)`` uint8; collect them with :meth:`stop_recording`.
        """
        if not isinstance(camera, str) or camera not in scene.CAMERA_NAMES:
            raise InvalidInputError(
                f"Unknown camera {camera!r}; the cameras are {', '.join(scene.CAMERA_NAMES)}."
            )
        rate = real(fps)
        if rate is None or not 1 <= rate <= 100:
            raise InvalidInputError(f"fps must be a number from 1 to 100, got {fps!r}.")
        episode = self._require_episode("start_recording")
        if episode.rig is None:
            raise BackendError("Recording needs rendering: create MujocoBackend(render=True).")
        self.stop_recording()
        self._recorder = Recorder(episode, camera, rate)
        episode.controller.tick_callbacks.append(self._recorder)

    def stop_recording(self) -> list[NDArray[np.uint8]]:
        """Stop recording; the frames recorded since :meth:`start_recording` (empty if none)."""
        recorder, self._recorder = self._recorder, None
        if recorder is None:
            return []
        if self._episode is not None and recorder in self._episode.controller.tick_callbacks:
            self._episode.controller.tick_callbacks.remove(recorder)
        return recorder.frames
