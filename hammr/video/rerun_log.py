"""Rerun recordings of a run: cameras, depth, point clouds, detections, the tool's path, the plan.

:class:`RerunRecording` takes ``run()``'s progress events and logs, on one timeline ``time``
(wall seconds since the run started):

- ``world/cameras/<name>``: each camera's pose (base frame) and pinhole; ``.../rgb`` its image
  (JPEG), ``.../depth`` its depth (m, at each look), ``.../detections`` the located objects as
  2D boxes;
- ``world/points/<name>``: each camera's point cloud in the robot base frame (m), coloured;
- ``world/detections``: the located objects as 3D boxes with labels;
- ``world/tool``: the measured tool position and ``world/tool/path`` its trajectory so far;
- ``plan``: each step starting and ending, as text on the timeline.

Each camera is logged at each look (sensing, the Motion agent's look) and, while the simulated
robot moves, streamed ``fps`` times a simulated second (image, pose and point cloud), so that
the cameras play along with the tool's trajectory. The frames come from the backend's cameras
through the protocol (``get_camera_observation``), and each costs a render of colour, depth and
the robot mask (about 0.1 s a camera on a small CPU), so the default is a modest
:data:`DEFAULT_FPS`; 0 logs the looks only. On a robot without a simulated clock the cameras are
logged at the end of each step instead.

The base frame is the world here: x forward, y left, z up, metres. Needs ``hammr[rerun]``.
"""

from __future__ import annotations

import logging
import math
import os
import time
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from hammr.errors import InvalidInputError
from hammr.progress import EventKind, RunEvent
from hammr.video.overlay import Detection3D, box_corners, project
from hammr.video.recorder import detections_of

if TYPE_CHECKING:
    from hammr.backend import Observation, RobotBackend

__all__ = ["DEFAULT_FPS", "MAX_FPS", "RerunRecording", "has_display"]

_log = logging.getLogger(__name__)

DEFAULT_FPS = 2
"""Camera frames streamed per simulated second while the robot moves, by default."""
MAX_FPS = 30
"""The most camera frames a simulated second that may be asked for."""
_POINT_STRIDE = 3
"""Every how many pixels (in each direction) a point of a look's cloud is logged."""
_STREAM_STRIDE = 6
"""The same for the clouds streamed during motion (a quarter of the points: a smaller file)."""
_JPEG_QUALITY = 90
"""JPEG quality of the logged camera images (a tenth of the raw size, hard to tell apart)."""
_TOOL_PERIOD = 0.05
"""Simulated seconds between logged tool positions (simulated robot)."""


def _check_fps(fps: object) -> float:
    if (
        isinstance(fps, bool)
        or not isinstance(fps, (int, float))
        or not math.isfinite(fps)
        or not 0 <= fps <= MAX_FPS
    ):
        raise InvalidInputError(
            f"The Rerun recording's camera rate must be a number of frames per simulated second "
            f"from 0 (the looks only) to {MAX_FPS}, got {fps!r}."
        )
    return float(fps)


def has_display() -> bool:
    """Whether a viewer window can open here (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _rerun() -> Any:
    try:
        import rerun
    except ImportError:
        raise InvalidInputError(
            "--rerun needs the Rerun extra: pip install 'hammr[rerun]'."
        ) from None
    return rerun


class RerunRecording:
    """Logs one run to a ``.rrd`` file or to a viewer.

    Args:
        backend: the robot (its measured tool position is logged; on the simulated robot, every
            ``_TOOL_PERIOD`` simulated seconds, elsewhere at each step).
        path: the ``.rrd`` file, or ``None`` to spawn a viewer (needs a display).
        fps: camera frames per simulated second streamed while the robot moves, from 0 (the
            looks only) to :data:`MAX_FPS`; each camera a look captured is streamed.

    Call :meth:`on_event` with each of ``run()``'s events, and :meth:`close` at the end. A
    camera that fails while streaming ends the stream (a warning in the recording and the
    log), never the motion.
    """

    def __init__(
        self,
        backend: RobotBackend,
        path: str | os.PathLike[str] | None,
        *,
        fps: float = DEFAULT_FPS,
    ) -> None:
        self.fps = _check_fps(fps)
        rr = _rerun()
        if path is None and not has_display():
            raise InvalidInputError(
                "--rerun without a file opens the viewer, but there is no display here; "
                "give a file: --rerun run.rrd."
            )
        self._rr = rr
        self.backend = backend
        self.stream = rr.RecordingStream("hammr")
        if path is None:
            self.stream.spawn()
        else:
            self.stream.save(os.fspath(path))
        self._started = time.perf_counter()
        self._path: list[list[float]] = []
        self._next_tool_time = 0.0
        self._next_frame_time = 0.0
        self._streaming = self.fps > 0
        self._hooked: Any = None
        self._cameras: dict[str, Observation] = {}
        self._found: tuple[Detection3D, ...] = ()
        self.stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    # ------------------------------------------------------------------ time
    def _now(self, elapsed: float | None = None) -> None:
        seconds = time.perf_counter() - self._started if elapsed is None else elapsed
        self.stream.set_time("time", duration=seconds)

    # ------------------------------------------------------------------ events
    def on_event(self, event: RunEvent) -> None:
        """Log what ``event`` carries."""
        self._now(event.elapsed)
        rr = self._rr
        if event.sensed is not None:
            for obs in event.sensed.observations:
                self.log_observation(obs)
            self._hook_ticks()
        if event.scene is not None:
            self.log_detections(event.scene)
        if event.kind is EventKind.STEP_STARTED and event.step is not None:
            step = event.step
            target = f" {step.target}" if step.target else ""
            self.stream.log(
                "plan", rr.TextLog(f"step {step.index}: {step.primitive.value}{target}")
            )
        elif event.kind is EventKind.STEP_FINISHED and event.outcome is not None:
            o = event.outcome
            level = "INFO" if o.success else "ERROR"
            text = f"step {o.index} {'done' if o.success else 'FAILED'}: {o.detail}"
            self.stream.log("plan", rr.TextLog(text, level=level))
            if self._hooked is None:
                self.log_tool()
                self._stream()
        elif event.kind in (EventKind.STAGE_STARTED, EventKind.STAGE_FINISHED):
            what = "starts" if event.kind is EventKind.STAGE_STARTED else "done"
            detail = f": {event.detail}" if event.detail else ""
            self.stream.log("plan", rr.TextLog(f"{event.stage} {what}{detail}", level="DEBUG"))

    def log_observation(self, obs: Observation, *, streamed: bool = False) -> None:
        """One camera: pose, pinhole, image and its base-frame point cloud, its depth unless
        ``streamed`` (a frame streamed during motion: the cloud carries the depth), and the
        located objects' 2D boxes once there are any."""
        rr = self._rr
        self._cameras[obs.camera] = obs
        entity = f"world/cameras/{obs.camera}"
        T = obs.T_base_camera
        self.stream.log(entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
        height, width = obs.rgb.shape[:2]
        self.stream.log(
            entity,
            rr.Pinhole(
                image_from_camera=obs.intrinsics,
                resolution=[width, height],
                camera_xyz=rr.ViewCoordinates.RDF,
            ),
        )
        bgr = np.ascontiguousarray(obs.rgb[..., ::-1])
        ok, jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, _JPEG_QUALITY])
        if ok:
            image = rr.EncodedImage(contents=jpeg.tobytes(), media_type="image/jpeg")
        else:  # pragma: no cover - an encoder that cannot write a uint8 image
            image = rr.Image(obs.rgb)
        self.stream.log(f"{entity}/rgb", image)
        if not streamed:
            self.stream.log(f"{entity}/depth", rr.DepthImage(obs.depth, meter=1.0))
        stride = _STREAM_STRIDE if streamed else _POINT_STRIDE
        points = obs.points[::stride, ::stride].reshape(-1, 3)
        colors = obs.rgb[::stride, ::stride].reshape(-1, 3)
        valid = np.all(np.isfinite(points), axis=1)
        self.stream.log(
            f"world/points/{obs.camera}",
            rr.Points3D(points[valid], colors=colors[valid], radii=0.002),
        )
        if self._found:
            self._log_boxes_2d(obs)

    def _stream(self) -> None:
        """A frame of every camera a look captured, through the protocol; a camera that
        fails ends the stream with a warning."""
        if not self._streaming:
            return
        for camera in tuple(self._cameras):
            try:
                obs = self.backend.get_camera_observation(camera)
            except Exception as exc:  # a recording must never stop the arm
                self._streaming = False
                text = (
                    f"recording: camera {camera!r} failed ({exc}); its frames and the other "
                    "cameras' are no longer streamed"
                )
                _log.warning(text)
                self.stream.log("plan", self._rr.TextLog(text, level="WARN"))
                return
            self.log_observation(obs, streamed=True)

    def log_detections(self, scene: Any) -> None:
        """The located objects: 3D boxes in the base frame, 2D boxes in each camera seen."""
        rr = self._rr
        found = detections_of(scene)
        if not found:
            return
        self._found = found
        self.stream.log(
            "world/detections",
            rr.Boxes3D(
                centers=[d.center for d in found],
                half_sizes=[[s / 2 for s in d.size] for d in found],
                rotation_axis_angles=[
                    rr.RotationAxisAngle(axis=[0.0, 0.0, 1.0], radians=d.yaw) for d in found
                ],
                labels=[d.label for d in found],
            ),
        )
        for obs in self._cameras.values():
            self._log_boxes_2d(obs)

    def _log_boxes_2d(self, obs: Observation) -> None:
        """The located objects as 2D boxes in ``obs``'s image: their boxes where they were
        seen, projected with the camera's pose of that frame, so that a moving camera's boxes
        move with its images; none in view clears the camera's boxes."""
        rr = self._rr
        boxes, labels = [], []
        for det in self._found:
            uv, front = project(box_corners(det), obs.intrinsics, obs.T_base_camera)
            if front.all():
                boxes.append([*uv.min(axis=0), *uv.max(axis=0)])
                labels.append(det.label)
        entity = f"world/cameras/{obs.camera}/detections"
        if boxes:
            self.stream.log(
                entity, rr.Boxes2D(array=boxes, array_format=rr.Box2DFormat.XYXY, labels=labels)
            )
        else:
            self.stream.log(entity, rr.Clear(recursive=False))

    def log_tool(self) -> None:
        """The measured tool position now, and the path so far."""
        rr = self._rr
        p = [float(v) for v in self.backend.get_state().tool_position]
        self._path.append(p)
        self.stream.log("world/tool", rr.Points3D([p], radii=0.008, colors=[[255, 64, 255]]))
        if len(self._path) > 1:
            self.stream.log("world/tool/path", rr.LineStrips3D([self._path], radii=0.002))

    def _hook_ticks(self) -> None:
        """On the simulated robot, log the tool every ``_TOOL_PERIOD`` simulated seconds and
        stream the cameras every ``1 / fps``, the first frame a period after the look."""
        controller = getattr(self.backend, "controller", None)
        if self._hooked is not None or controller is None:
            return
        data = self.backend.data  # type: ignore[attr-defined]
        self._next_tool_time = float(data.time)
        period = 1.0 / self.fps if self.fps > 0 else math.inf
        self._next_frame_time = float(data.time) + period

        def tick() -> None:
            if data.time + 1e-9 >= self._next_tool_time:
                self._next_tool_time += _TOOL_PERIOD
                self._now()
                self.log_tool()
            if data.time + 1e-9 >= self._next_frame_time:
                self._next_frame_time += period
                self._now()
                self._stream()

        controller.tick_callbacks.append(tick)
        self._hooked = (controller, tick)

    def close(self) -> None:
        """Stop logging and finish the file (idempotent)."""
        if self._hooked is not None:
            controller, tick = self._hooked
            if tick in controller.tick_callbacks:
                controller.tick_callbacks.remove(tick)
            self._hooked = None
        self.stream.flush()
        self.stream.disconnect()
