"""LiveView: the simulator paced to wall-clock time and its camera streamed while the arm moves.

A simulated arm runs as fast as the CPU allows; a person cannot follow (or stop) that. The
live view hooks the simulator's control ticks (``controller.tick_callbacks``, called on the
robot thread after every control period): each tick it sleeps until the wall clock has caught
up with simulated time divided by :attr:`LiveView.pace`, and at most :attr:`LiveView.fps` times
per wall-clock second it renders one camera and keeps it as the latest JPEG frame.

It needs the simulator's episode handles (``controller``, ``camera_rig``, ``data``); for any
other backend :meth:`LiveView.attach` returns ``False`` and the page shows frames taken
between episodes only.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError

__all__ = ["Frame", "LiveView", "encode_jpeg"]

_REANCHOR = 0.25
"""Wall seconds without a tick after which pacing starts afresh (the arm was idle)."""


def encode_jpeg(rgb: NDArray[np.uint8], quality: int = 80) -> bytes:
    """An ``(H, W, 3)`` RGB uint8 image as JPEG bytes."""
    ok, buf = cv2.imencode(
        ".jpg",
        cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR),
        [cv2.IMWRITE_JPEG_QUALITY, quality],
    )
    if not ok:
        raise ValueError("JPEG encoding failed")
    return bytes(buf)


class Frame:
    """One streamed frame: ``seq`` counts up from 1; ``sim_time`` in simulated seconds."""

    __slots__ = ("jpeg", "seq", "sim_time", "wall_time")

    def __init__(self, seq: int, jpeg: bytes, sim_time: float, wall_time: float) -> None:
        self.seq = seq
        self.jpeg = jpeg
        self.sim_time = sim_time
        self.wall_time = wall_time


class LiveView:
    """Paces a simulated episode and keeps its latest camera frame (thread-safe to read).

    Args:
        camera: the camera streamed.
        fps: frames rendered per wall-clock second at most while the arm moves (1 to 60).
        pace: simulated seconds per wall-clock second (1.0: real time; 2.0: twice as fast);
            ``None`` runs the simulator unpaced.
    """

    def __init__(self, camera: str = "front", *, fps: float = 12.0, pace: float | None = 1.0):
        if not isinstance(fps, (int, float)) or not 1.0 <= fps <= 60.0:
            raise InvalidInputError(f"fps must be a number from 1 to 60, got {fps!r}.")
        if pace is not None and (not isinstance(pace, (int, float)) or not 0.05 <= pace <= 20.0):
            raise InvalidInputError(
                f"pace must be simulated seconds per wall second from 0.05 to 20, got {pace!r}."
            )
        self.camera = camera
        self.fps = float(fps)
        self.pace = None if pace is None else float(pace)
        self._lock = threading.Condition()
        self._frame: Frame | None = None
        self._rig: Any = None
        self._data: Any = None
        self._anchor: tuple[float, float] | None = None  # (wall, sim) when pacing began
        self._last_tick = 0.0
        self._last_frame = 0.0

    def attach(self, backend: object) -> bool:
        """Hook the backend's current episode (call on the robot thread after every
        ``load_task``); ``False`` when the backend is not a simulator this view can pace."""
        try:
            controller = backend.controller  # type: ignore[attr-defined]
            rig = backend.camera_rig  # type: ignore[attr-defined]
            data = backend.data  # type: ignore[attr-defined]
        except Exception:  # not a simulator, or no episode / no rendering
            return False
        self._rig, self._data, self._anchor = rig, data, None
        if self not in controller.tick_callbacks:
            controller.tick_callbacks.append(self)
        self.capture()
        return True

    def capture(self) -> None:
        """Render the streamed camera now (robot thread) and keep it as the latest frame."""
        if self._rig is None:
            return
        rgb = self._rig.picture(self.camera, self._data)
        self._publish(encode_jpeg(rgb), float(self._data.time))

    def __call__(self) -> None:
        """One control tick of the simulator (robot thread)."""
        now = time.perf_counter()
        sim = float(self._data.time)
        if self._anchor is None or now - self._last_tick > _REANCHOR:
            self._anchor = (now, sim)
        if self.pace is not None:
            due = self._anchor[0] + (sim - self._anchor[1]) / self.pace
            if due > now:
                time.sleep(due - now)
                now = due
        self._last_tick = now
        if now - self._last_frame >= 1.0 / self.fps:
            self._last_frame = now
            self.capture()

    def _publish(self, jpeg: bytes, sim_time: float) -> None:
        with self._lock:
            seq = 1 if self._frame is None else self._frame.seq + 1
            self._frame = Frame(seq, jpeg, sim_time, time.time())
            self._lock.notify_all()

    def latest(self) -> Frame | None:
        """The newest frame, ``None`` before the first."""
        with self._lock:
            return self._frame

    def wait_newer(self, seq: int, timeout: float) -> Frame | None:
        """The first frame newer than ``seq``, waiting up to ``timeout`` s (``None`` if none)."""
        with self._lock:
            self._lock.wait_for(
                lambda: self._frame is not None and self._frame.seq > seq, timeout=timeout
            )
            frame = self._frame
        return frame if frame is not None and frame.seq > seq else None
