"""A cancel token watched while a robot call is running: once it is set, the arm is stopped
from the watcher's own thread, without waiting for the call to return.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable
from types import TracebackType

from hammr.agents.motion.results import CancelToken

POLL = 0.01
"""How often the token is read while a call runs, s (a token need offer ``is_set()`` only)."""
RESTOP = 0.5
"""How often ``stop()`` is repeated while the call has still not returned after it, s: a stop
that reached the robot just before the call began its motion may have been cleared by it."""


class CancelWatch:
    """Watches ``token`` during one robot call (``with CancelWatch(token, stop): call()``).

    When the token is set while the call runs, ``stop`` is called from the watcher's thread
    (and again every :data:`RESTOP` seconds until the call returns). :attr:`fired` then says
    so; the caller treats the call as stopped, whatever it returned.

    Args:
        token: the cancel token (anything with ``is_set()``), or ``None``: nothing is watched.
        stop: halts the robot; safe to call from another thread (``RobotBackend.stop``).
    """

    def __init__(self, token: CancelToken | None, stop: Callable[[], object]) -> None:
        self._token = token
        self._stop = stop
        self._done = threading.Event()
        self._fired = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def fired(self) -> bool:
        """Whether the token was seen set during the call (the arm was then stopped)."""
        return self._fired.is_set()

    def __enter__(self) -> CancelWatch:
        if self._token is not None:
            self._thread = threading.Thread(target=self._watch, name="hammr-cancel", daemon=True)
            self._thread.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._done.set()

    def _set(self) -> bool:
        assert self._token is not None
        try:
            return bool(self._token.is_set())
        except Exception:  # a token that cannot say: stop, as the safe reading
            return True

    def _watch(self) -> None:
        while not self._set():
            if self._done.wait(POLL):
                return
        while not self._done.is_set():
            self._fired.set()
            with contextlib.suppress(Exception):  # the caller stops and records it again
                self._stop()
            if self._done.wait(RESTOP):
                return
