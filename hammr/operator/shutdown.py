"""How a process that holds a robot ends: SIGTERM and SIGHUP end it as SIGINT (Ctrl-C) does.

A service manager stops a server with SIGTERM, a closed terminal sends SIGHUP; both must stop
the arm, close the operator core (its audit log's ``operator.closed``) and remove what the
server made, exactly as Ctrl-C does. Within :class:`Shutdown`, SIGTERM and SIGHUP are handed
to whatever answers SIGINT at that moment (asyncio's runner, uvicorn's graceful shutdown, or
Python's ``KeyboardInterrupt``), so that each transport ends by its own path; the server then
cleans up once, with every further signal noted but no longer interrupting the clean-up.

A transport that no signal can end in time (MCP over stdio, whose reader blocks on stdin)
runs on a thread of its own (:meth:`Shutdown.serve_on_thread`): a signal ends the wait for it.

Exit statuses (:data:`EXIT_STATUS`): 130 after SIGINT, as a shell reports Ctrl-C; 0 after
SIGTERM or SIGHUP, which a service manager (systemd, supervisord, Docker) asked for and which
ended cleanly. A clean-up cut short by SIGKILL is the one end this cannot cover.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import Any

from hammr.errors import InvalidInputError

__all__ = ["EXIT_STATUS", "Shutdown", "serve_http"]

EXIT_STATUS: dict[int, int] = {signal.SIGINT: 130, signal.SIGTERM: 0, signal.SIGHUP: 0}
"""The exit status of a server that a signal ended."""

_ENDING = (signal.SIGTERM, signal.SIGHUP)


class Shutdown:
    """Within ``with Shutdown() as ending:``, SIGTERM and SIGHUP act as SIGINT does.

    The serving call ends (by ``KeyboardInterrupt``, which the server catches and reports
    with :meth:`interrupted`); :meth:`hold` then makes every later SIGINT, SIGTERM or SIGHUP
    a note only, so that the clean-up (stop the arm, close the operator, remove folders) runs
    to its end. The previous handlers come back on leaving. Signals belong to the main thread:
    elsewhere this changes nothing.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        """The signal that ended serving (``None``: none did)."""
        self._held = False
        self._woken: threading.Event | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> Shutdown:
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in _ENDING}
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum
        if self._woken is not None:  # serving on a thread (see serve_on_thread)
            self._woken.set()
            return
        if self._held:
            return
        answer = signal.getsignal(signal.SIGINT)
        if callable(answer):  # asyncio's runner, uvicorn, or Python's KeyboardInterrupt
            answer(signal.SIGINT, frame)
        else:  # SIGINT ignored (a background job): end all the same
            raise KeyboardInterrupt

    def serve_on_thread(self, run: Callable[[], object], name: str) -> None:
        """Run ``run()`` on a thread of its own until it returns, or until SIGINT, SIGTERM or
        SIGHUP comes: then return at once, leaving the thread to the end of the process.

        For a transport that no signal can end in time (MCP over stdio: its reader thread
        blocks on stdin until the client writes or closes it). An exception of ``run()`` is
        raised here.
        """
        woken = self._woken = threading.Event()
        failure: list[BaseException] = []

        def target() -> None:
            try:
                run()
            except BaseException as exc:  # raised again on the main thread
                failure.append(exc)
            finally:
                woken.set()

        if threading.current_thread() is threading.main_thread():
            self._previous.setdefault(signal.SIGINT, signal.signal(signal.SIGINT, self._handle))
        threading.Thread(target=target, name=name, daemon=True).start()
        woken.wait()
        if failure and self.signum is None:
            raise failure[0]

    def interrupted(self) -> None:
        """Serving ended by ``KeyboardInterrupt``: SIGINT, unless SIGTERM or SIGHUP came."""
        if self.signum is None:
            self.signum = signal.SIGINT

    def hold(self) -> None:
        """From now on a signal is noted and interrupts nothing (the clean-up runs to its end)."""
        self._held = True
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, *_ENDING):
                previous = signal.signal(signum, self._handle)
                self._previous.setdefault(signum, previous)

    @property
    def name(self) -> str | None:
        """The ending signal's name (``"SIGTERM"``), ``None`` when none came."""
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """The process's exit status: 0 when no signal ended it, else :data:`EXIT_STATUS`."""
        return 0 if self.signum is None else EXIT_STATUS.get(self.signum, 128 + self.signum)


def serve_http(app: Any, host: str, port: int) -> None:
    """Serve the ASGI ``app`` with uvicorn on ``host:port`` until a signal ends it.

    Unlike ``uvicorn.run``, an interrupt is not swallowed: after uvicorn's graceful shutdown
    the ``KeyboardInterrupt`` reaches the caller, which stops the arm and closes the operator.

    Raises:
        InvalidInputError: the server could not start (the port is taken, say).
    """
    import uvicorn

    server = uvicorn.Server(uvicorn.Config(app, host=host, port=port, log_level="warning"))
    server.run()
    if not server.started:
        raise InvalidInputError(
            f"Could not serve on {host}:{port} (see the message above); is another server "
            "using that port? Choose another with --port."
        )
