"""Record a simulated episode to video as it runs: one or more cameras, annotated, H.264.

:class:`EpisodeVideo` hooks the simulator's control loop (its evaluation interface, never the
agents'): every ``1 / fps`` simulated seconds it renders each chosen camera, draws the current
step, the located objects and the tool goal, puts the cameras side by side and hands the frame to
the encoder. Nothing is kept in memory between frames.

Feed it ``run()``'s progress events (:meth:`EpisodeVideo.on_event`) to show the step and the
detections: each box is labelled with the object's key in the grounded plan (``"red cube#2"``)
and the simulated time it was seen there, since a box stays where its object was seen.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError
from hammr.progress import EventKind, RunEvent
from hammr.video.overlay import Detection3D, FrameAnnotations, draw
from hammr.video.writer import VideoWriter

if TYPE_CHECKING:
    from hammr.agents import SceneEstimate
    from hammr.sim import MujocoBackend

__all__ = ["EpisodeVideo", "detections_of"]


def detections_of(scene: SceneEstimate, seen: float | None = None) -> tuple[Detection3D, ...]:
    """The located objects of ``scene`` as boxes to draw (base frame).

    Each is labelled with the key the grounded plan gives it (``"red cube#2"``: the phrase and
    the instance, 1 = best) and perception's confidence; with ``seen`` (s, on the clock the
    recording shows), also when it was seen there: a box stays where its object was seen,
    and an object the arm has since moved is no longer in it.
    """
    when = "" if seen is None else f", seen at {seen:.2f} s"
    found = []
    for phrase, instances in scene.objects.items():
        for i, obj in enumerate(instances):
            found.append(
                Detection3D(
                    label=f"{phrase}#{i + 1} {obj.confidence:.2f}{when}",
                    center=(
                        float(obj.position[0]),
                        float(obj.position[1]),
                        float(obj.position[2]),
                    ),
                    size=(float(obj.size[0]), float(obj.size[1]), float(obj.size[2])),
                    yaw=float(obj.yaw or 0.0),
                )
            )
    return tuple(found)


class EpisodeVideo:
    """Writes what the simulated cameras see to ``path`` while the robot moves.

    Args:
        backend: the simulated robot (rendering on).
        path: the ``.mp4`` file.
        cameras: cameras to show side by side, left to right.
        fps: frames per simulated second, in [1, 100].
        annotate: draw the step, detections and tool goal.

    Call :meth:`start` after the task is loaded and :meth:`close` at the end (also on errors:
    what was recorded so far stays playable).
    """

    def __init__(
        self,
        backend: MujocoBackend,
        path: str | os.PathLike[str],
        *,
        cameras: Sequence[str] = ("front",),
        fps: float = 25.0,
        annotate: bool = True,
    ) -> None:
        names = tuple(cameras)
        unknown = [c for c in names if c not in backend.cameras()]
        if not names or unknown:
            raise InvalidInputError(
                f"Unknown camera(s) {unknown or names}; the cameras are "
                f"{', '.join(backend.cameras())}."
            )
        self.backend = backend
        self.cameras = names
        self.writer = VideoWriter(path, fps=fps)
        self.period = 1.0 / self.writer.fps
        self.annotate = annotate
        self.notes = FrameAnnotations()
        self._next_time = 0.0
        self._attached = False

    @property
    def frames(self) -> int:
        """Frames written so far."""
        return self.writer.frames

    def start(self) -> EpisodeVideo:
        """Write the first frame now and one every ``1 / fps`` simulated seconds from now."""
        self._next_time = float(self.backend.data.time)
        self.backend.controller.tick_callbacks.append(self._tick)
        self._attached = True
        self._tick()
        return self

    def on_event(self, event: RunEvent) -> None:
        """Update what is drawn from one of ``run()``'s progress events."""
        if event.kind is EventKind.STEP_STARTED and event.step is not None:
            step = event.step
            total = len(event.plan.steps) if event.plan is not None else 0
            target = f" {step.target}" if step.target else ""
            title = f"step {step.index}/{total}: {step.primitive.value}{target}"
            self.notes = FrameAnnotations(title, self.notes.detections, None, self.notes.footer)
        elif event.kind is EventKind.STEP_FINISHED and event.outcome is not None:
            mark = "done" if event.outcome.success else "FAILED"
            title = f"{self.notes.title} - {mark}"
            self.notes = FrameAnnotations(title, self.notes.detections, None, self.notes.footer)
        elif event.scene is not None:
            seen = detections_of(event.scene, float(self.backend.data.time))
            self.notes = FrameAnnotations(
                self.notes.title, seen, self.notes.goal, self.notes.footer
            )
        elif event.kind is EventKind.STAGE_STARTED and event.plan is not None:
            self.notes = FrameAnnotations(
                event.plan.command, self.notes.detections, self.notes.goal, self.notes.footer
            )

    def _goal(self) -> tuple[float, float, float] | None:
        """The current move's goal (base frame), as the simulated controller holds it."""
        goal = getattr(self.backend.controller, "move_goal", None)
        if goal is None:
            return None
        p = np.asarray(goal, dtype=float) - self.backend.base_position
        return (float(p[0]), float(p[1]), float(p[2]))

    def _tick(self) -> None:
        data = self.backend.data
        if data.time + 1e-9 < self._next_time:
            return
        self._next_time += self.period
        self.writer.write(self.render())

    def render(self) -> NDArray[np.uint8]:
        """The frame for now: every camera side by side, annotated."""
        rig = self.backend.camera_rig
        data = self.backend.data
        images = []
        goal = self._goal() if self.annotate else None
        for camera in self.cameras:
            image = rig.picture(camera, data)
            if self.annotate:
                notes = FrameAnnotations(
                    self.notes.title if camera == self.cameras[0] else camera,
                    self.notes.detections,
                    goal,
                    f"{camera}  t = {data.time:.2f} s",
                )
                draw(image, notes, rig.intrinsics(camera), rig.T_base_camera(camera, data))
            images.append(image)
        return images[0] if len(images) == 1 else np.concatenate(images, axis=1)

    def close(self) -> None:
        """Stop recording and finish the file (idempotent)."""
        if self._attached:
            callbacks = self.backend.controller.tick_callbacks
            if self._tick in callbacks:
                callbacks.remove(self._tick)
            self._attached = False
        self.writer.close()

    def __enter__(self) -> EpisodeVideo:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
