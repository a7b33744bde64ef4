"""MuJoCo's own viewer on the simulated scene while a plan runs (``hammr run --viewer``).

The viewer is MuJoCo's passive viewer (``mujoco.viewer.launch_passive``): a window, drawn by
GLFW on the desktop's display, that shows the current episode's model and is synced from the
simulation as it steps. It looks only. The window is given a copy of the model and of the
simulation's data, overwritten from the simulation at each update, so what its keys and mouse
can do to a passive viewer's data (a reset, a perturbation with Ctrl and the mouse, a keyframe,
zeroing the controls; its sync also clears ``xfrc_applied``) never reaches the simulation; the
camera moves freely. Closing the window stops nothing (the plan runs on). Offscreen camera
rendering (``MUJOCO_GL``, ``egl`` by default) is unaffected: the window has a GL context of its
own.
"""

from __future__ import annotations

import copy
import os
import queue
import sys
import threading
import time
import warnings
from typing import Any

from hammr.errors import BackendError, InvalidInputError

__all__ = ["OPEN_TIMEOUT_S", "SimViewer", "check_viewer"]

OPEN_TIMEOUT_S = 30.0
"""Wall seconds the window may take to open before :class:`SimViewer` gives up."""

_BEHIND_S = 0.1
"""Wall seconds the simulation may fall behind the clock before real-time pacing starts anew
(a pause between moves, for approval or perception, is not made up by running fast)."""

_VIEW_TARGET_WORLD = (-0.1, 0.0, 1.0)
"""Where the window's camera looks at first, world frame, m: above the table between the base
and the workspace's centre (the mouse moves it from there)."""
_VIEW_DISTANCE = 1.7
"""The camera's distance from that point at first, m."""
_VIEW_AZIMUTH, _VIEW_ELEVATION = 145.0, -30.0
"""The camera's first direction, degrees (MuJoCo's free camera: from the front, to the left of
the arm, looking down)."""

_NO_VIEWER = "use --video FILE.mp4, --rerun FILE.rrd or `hammr serve` instead"


def check_viewer() -> None:
    """Whether MuJoCo's viewer can open a window here; raises if it cannot.

    Raises:
        BackendError: no display (no ``DISPLAY`` or ``WAYLAND_DISPLAY``), GLFW cannot start on
            it, or MuJoCo's viewer cannot be loaded; the message says what to do.
    """
    if sys.platform == "darwin":
        raise BackendError(
            "--viewer is not supported on macOS (MuJoCo's passive viewer needs `mjpython` "
            f"there); {_NO_VIEWER}."
        )
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise BackendError(
            "--viewer opens a window, but there is no display here (DISPLAY is not set): run on "
            f"a desktop, under a virtual one (xvfb-run hammr run --viewer ...), or {_NO_VIEWER}."
        )
    glfw = _glfw()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        started = glfw.init()
    if not started:
        why = "; ".join(str(w.message) for w in caught) or "no reason given"
        raise BackendError(
            f"--viewer could not open the display {os.environ.get('DISPLAY') or ''!s}"
            f"{os.environ.get('WAYLAND_DISPLAY') or ''} ({why}); check that it runs, or "
            f"{_NO_VIEWER}."
        )


def _glfw() -> Any:
    try:
        import glfw
        import mujoco.viewer  # noqa: F401  (loads GLFW's library into MuJoCo)
    except (ImportError, RuntimeError, OSError) as exc:
        raise BackendError(
            f"--viewer needs GLFW, which MuJoCo's viewer draws with ({exc}); install the GLFW "
            f"library (pip install glfw; on Debian apt-get install libglfw3) or {_NO_VIEWER}."
        ) from None
    return glfw


class SimViewer:
    """MuJoCo's passive viewer on the current episode of a simulated robot.

    Opens the window on the episode loaded now, updates it from the simulation after each
    control tick (at most ``fps`` times a wall second) and at each of ``run()``'s progress
    events, and closes it on :meth:`close`. A later ``load_task`` builds a new model that this
    window does not show: open a new viewer for it.

    Args:
        backend: a :class:`~hammr.sim.backend.MujocoBackend` with a task loaded.
        realtime: while the window is open, pace the simulation so that a simulated second
            takes at least a wall second, so motions play at their real speed (the run then
            lasts at least its robot time). ``False`` shows the simulation as fast as it runs;
            the window then shows the end of a move only at the next update (a tick, an event
            or :meth:`sync`).
        fps: the window's updates per wall second, 1 to 240.

    Raises:
        InvalidInputError: ``backend`` is not the simulator, or a bad ``fps``/``realtime``.
        BackendError: no task loaded, no display, or the window did not open.
    """

    def __init__(self, backend: object, *, realtime: bool = True, fps: float = 60.0) -> None:
        from hammr.sim.backend import MujocoBackend

        if not isinstance(backend, MujocoBackend):
            raise InvalidInputError(
                "The viewer shows MuJoCo's simulated scene only, and this robot is "
                f"{type(backend).__name__}; for another robot {_NO_VIEWER}."
            )
        if not isinstance(realtime, bool):
            raise InvalidInputError(f"realtime must be True or False, got {realtime!r}.")
        if isinstance(fps, bool) or not isinstance(fps, int | float) or not 1 <= fps <= 240:
            raise InvalidInputError(f"fps must be a number from 1 to 240, got {fps!r}.")
        import mujoco

        self.model = backend.model  # raises BackendError when no task is loaded
        self.data = backend.data
        self._controller = backend.controller
        self.realtime = realtime
        self.period = 1.0 / float(fps)
        check_viewer()
        # What the window is given and may change: copies, overwritten at each update.
        self.shown_model = copy.copy(self.model)
        self.shown_data = mujoco.MjData(self.shown_model)
        mujoco.mj_copyData(self.shown_data, self.shown_model, self.data)
        self._handle = _launch(self.shown_model, self.shown_data)
        with self._handle.lock():
            camera = self._handle.cam
            camera.lookat[:] = _VIEW_TARGET_WORLD
            camera.distance = _VIEW_DISTANCE
            camera.azimuth = _VIEW_AZIMUTH
            camera.elevation = _VIEW_ELEVATION
        self.syncs = 0
        """How many times the window was updated from the simulation."""
        self._last_sync = -float("inf")
        self._anchor = (time.monotonic(), float(self.data.time))
        self._controller.tick_callbacks.append(self._tick)
        self.sync()

    def is_running(self) -> bool:
        """Whether the window is open (``False`` after :meth:`close` or once the user closed it)."""
        return self._handle is not None and bool(self._handle.is_running())

    def sync(self) -> None:
        """Show the simulation's state now (does nothing once the window is closed)."""
        if self.is_running():
            import mujoco

            assert self._handle is not None
            with self._handle.lock():
                mujoco.mj_copyData(self.shown_data, self.shown_model, self.data)
            self._handle.sync()
            self.syncs += 1
            self._last_sync = time.monotonic()

    def on_event(self, event: object) -> None:
        """A progress event of ``run()``: show the state it reports on."""
        self.sync()

    def close(self) -> None:
        """Close the window and stop following the simulation (idempotent)."""
        if self._tick in self._controller.tick_callbacks:
            self._controller.tick_callbacks.remove(self._tick)
        handle, self._handle = self._handle, None
        if handle is not None:
            handle.close()

    def __enter__(self) -> SimViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _tick(self) -> None:
        if not self.is_running():
            return
        now = time.monotonic()
        if self.realtime:
            wall0, sim0 = self._anchor
            ahead = (float(self.data.time) - sim0) - (now - wall0)
            if ahead > 0:
                time.sleep(ahead)
                now = time.monotonic()
            elif ahead < -_BEHIND_S:
                self._anchor = (now, float(self.data.time))
        if now - self._last_sync >= self.period:
            self.sync()


def _launch(model: Any, data: Any) -> Any:
    """``mujoco.viewer.launch_passive`` with a time limit: where the window cannot be made, the
    viewer's own thread fails and ``launch_passive`` would wait for ever."""
    import mujoco.viewer

    answer: queue.Queue[tuple[bool, Any]] = queue.Queue(1)

    def launch() -> None:
        try:
            handle = mujoco.viewer.launch_passive(
                model, data, show_left_ui=False, show_right_ui=False
            )
        except Exception as exc:  # handed to the caller's thread below
            answer.put((False, exc))
        else:
            answer.put((True, handle))

    threading.Thread(target=launch, name="hammr-viewer-open", daemon=True).start()
    try:
        opened, value = answer.get(timeout=OPEN_TIMEOUT_S)
    except queue.Empty:
        raise BackendError(
            f"MuJoCo's viewer did not open a window within {OPEN_TIMEOUT_S:.0f} s (the display "
            f"may lack OpenGL: GLX); {_NO_VIEWER}."
        ) from None
    if not opened:
        raise BackendError(f"MuJoCo's viewer could not open: {value}; {_NO_VIEWER}.")
    return value
