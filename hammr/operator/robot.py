"""RobotThread: one thread owns every call into a robot backend; stop() never waits for it.

A backend's cameras may hold a rendering context bound to the thread that made it (MuJoCo's
EGL renderer does), and a robot driver is rarely safe to call from two threads at once. The
operator core therefore sends every backend call to one dedicated thread, in order. Only
:meth:`RobotBackend.stop`, which the protocol makes safe from any thread, is called directly,
so a stop reaches the arm while a move is still running on the robot thread.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

from hammr.backend import RobotBackend
from hammr.errors import BackendError

__all__ = ["RobotThread"]

logger = logging.getLogger(__name__)

T = TypeVar("T")


class RobotThread:
    """Runs callables on the robot's own thread, one at a time, in submission order.

    Args:
        backend: the robot every call is about.
    """

    def __init__(self, backend: RobotBackend) -> None:
        self.backend = backend
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="hammr-robot")
        self._closed = threading.Event()

    def submit(self, fn: Callable[[], T]) -> Future[T]:
        """Queue ``fn`` for the robot thread; its future carries the result or the error."""
        if self._closed.is_set():
            raise BackendError("The robot thread was closed; start a new operator.")
        return self._pool.submit(fn)

    def call(self, fn: Callable[[], T]) -> T:
        """Run ``fn`` on the robot thread and wait for its result (its error is raised here)."""
        return self.submit(fn).result()

    def stop(self) -> None:
        """Halt the arm at once, from the calling thread (never queued behind a move)."""
        self.backend.stop()

    def close(self) -> None:
        """Finish queued calls, release the backend's resources on this thread (its own
        ``close()``, when it has one: a rendering context bound to the robot thread can be freed
        only there), and end the thread; later submissions raise BackendError. A failing
        ``close()`` is logged, not raised."""
        closing = None
        closer = getattr(self.backend, "close", None)
        if callable(closer) and not self._closed.is_set():
            closing = self._pool.submit(closer)
        self._closed.set()
        self._pool.shutdown(wait=True)
        failed = None if closing is None else closing.exception()
        if failed is not None:
            name = type(failed).__name__
            logger.warning("Closing the robot backend failed: %s: %s", name, failed)
