"""One simulated episode: laying a task out until its objects are in view, and what it holds.

Frames: the episode's MuJoCo model and data are in the world frame; the backend converts to
the robot base frame for everything it hands out. Times are simulated seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.errors import BackendError
from hammr.sim import robot, scene
from hammr.sim.arm_ik import ArmIK, ControllerSettings
from hammr.sim.cameras import CameraRig
from hammr.sim.controller import ArmController
from hammr.sim.randomize import Randomizer
from hammr.sim.tasks.base import Layout, Task
from hammr.sim.tasks.reach import LAYOUT_DRAWS
from hammr.sim.visibility import seen
from hammr.sim.world import SimWorld

__all__ = ["SETTLE_TIME", "VIEW_REDRAWS", "Episode", "LaidOut", "Recorder", "lay_out"]

SETTLE_TIME = 0.3
"""Simulated seconds objects are left to settle after a task is loaded."""
VIEW_REDRAWS = 50
"""Layouts drawn at most until the task's ``in_view`` objects are seen (the last is kept)."""


@dataclass
class Episode:
    """The loaded episode: the task and its layout, the compiled scene and its controller."""

    task: Task
    layout: Layout
    variation: int
    seed: int
    model: mujoco.MjModel
    data: mujoco.MjData
    controller: ArmController
    world: SimWorld
    rig: CameraRig | None
    randomized: bool = False
    look: scene.SceneLook = scene.NOMINAL_LOOK


@dataclass(frozen=True, eq=False)
class LaidOut:
    """A layout compiled, the arm at home and the objects settled (see :func:`lay_out`)."""

    layout: Layout
    look: scene.SceneLook
    model: mujoco.MjModel
    data: mujoco.MjData
    controller: ArmController


def lay_out(
    task: Task,
    variation: int,
    rng: np.random.Generator,
    randomizer: Randomizer | None,
    *,
    image_size: tuple[int, int],
    settings: ControllerSettings,
    ik: ArmIK,
) -> LaidOut:
    """Draw layouts of ``task`` from ``rng`` (sizes and looks from ``randomizer``, ``None``:
    nominal) until some camera sees each of its ``in_view`` objects, at most
    ``VIEW_REDRAWS`` (the last is kept); each is compiled for images of ``image_size``
    ``(width, height)`` pixels, the arm set at home with the gripper open and the objects left
    to settle for ``SETTLE_TIME``. The layout's info counts every draw (``LAYOUT_DRAWS``).

    Raises:
        BackendError: a layout that does not compile (a task bug).
    """
    draws = 0
    for _ in range(VIEW_REDRAWS):
        if randomizer:
            layout = task.sample(rng, variation, randomizer)
        else:
            layout = task.sample(rng, variation)
        draws += int(layout.info.get(LAYOUT_DRAWS, 1))  # type: ignore[call-overload]
        look = randomizer.scene_look() if randomizer else scene.NOMINAL_LOOK
        try:
            model = scene.build_model(layout, offscreen=image_size, look=look)
        except ValueError as exc:
            raise BackendError(f"The layout of {task.name} does not compile: {exc}") from exc
        data = mujoco.MjData(model)
        controller = ArmController(model, data, settings, ik=ik)
        for joint, value in layout.initial_joints.items():
            data.qpos[model.joint(joint).qposadr[0]] = value
        controller.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
        controller.hold(SETTLE_TIME)
        if _in_view(task, layout, model, data, image_size[0] / image_size[1]):
            break
    if draws > 1:
        layout = replace(layout, info={**layout.info, LAYOUT_DRAWS: draws})
    return LaidOut(layout, look, model, data, controller)


def _in_view(
    task: Task, layout: Layout, model: mujoco.MjModel, data: mujoco.MjData, aspect: float
) -> bool:
    """Whether some camera sees each of the task's ``in_view`` objects (on a copy of
    ``data``: the episode's own state is left as it is); ``aspect`` is width / height."""
    if not task.in_view:
        return True
    probe = mujoco.MjData(model)
    probe.qpos[:] = data.qpos
    mujoco.mj_kinematics(model, probe)
    mujoco.mj_camlight(model, probe)
    return all(
        seen(model, probe, layout.objects[role].body, scene.CAMERA_NAMES, aspect)
        for role in task.in_view
    )


class Recorder:
    """Renders one camera of ``episode`` every ``1 / fps`` simulated seconds, when called
    after each control tick."""

    def __init__(self, episode: Episode, camera: str, fps: float) -> None:
        assert episode.rig is not None
        self.rig = episode.rig
        self.data = episode.data
        self.camera = camera
        self.period = 1.0 / fps
        self.next_time = float(episode.data.time)
        self.frames: list[NDArray[np.uint8]] = []

    def __call__(self) -> None:
        if self.data.time + 1e-9 >= self.next_time:
            self.frames.append(self.rig.picture(self.camera, self.data))
            self.next_time += self.period
