"""How a hammr process ends: every signal that would end it ends it as Ctrl-C does.

A service manager stops a server with SIGTERM, a closed terminal sends SIGHUP, Ctrl-\\ sends
SIGQUIT, and SIGUSR1 or SIGUSR2 (which hammr gives no meaning of its own) would by default
kill the process where it stands. Within :class:`Shutdown` each of them (:data:`ENDING`) ends
the process as SIGINT does: the arm stopped, the operator core closed (its audit log's
``operator.closed``), what the server made removed. Only SIGKILL (and a power cut) cannot be
covered.

The first ending signal ends the serving call: it raises ``KeyboardInterrupt`` in the main
thread, or, while a transport is served with a wake-up of its own (:meth:`Shutdown.waking`:
uvicorn's graceful shutdown, the stdio thread's wait), calls that instead, so that no
transport's own handlers see the signal and none prints a traceback. Every later signal is
noted and interrupts nothing: the clean-up runs to its end, and the process says one line.
A write that must be whole (an audit record and its anchor) is a :func:`deferred` section:
the interrupt comes when it is done.
A later signal while uvicorn is still closing its connections hurries that (as a second
Ctrl-C does in uvicorn), never the clean-up after it.

A transport that no signal can end in time (MCP over stdio, whose reader blocks on stdin)
runs on a thread of its own (:meth:`Shutdown.serve_on_thread`): a signal ends the wait for it.
HTTP is served by :func:`hammr.operator.shutdown.serve_http`.

Exit statuses of a server (:data:`EXIT_STATUS`): 130 after SIGINT, as a shell reports Ctrl-C;
0 after SIGTERM or SIGHUP, which a service manager (systemd, supervisord, Docker) asks for and
which ended cleanly; 128 + the signal's number after any other (131 after SIGQUIT, 138 and 140
after SIGUSR1 and SIGUSR2), so that a service manager sees an end nobody asked it for as a
failure. A command that does one job and then ends (``hammr run``, ``hammr eval``) exits 130
after any of them: its job was interrupted.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType, TracebackType
from typing import Any

__all__ = ["ENDING", "EXIT_STATUS", "Shutdown", "Wake", "deferred"]

ENDING: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name)
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2")
    if hasattr(signal, name)
)
"""The signals that end a process within :class:`Shutdown`, each as Ctrl-C does."""

EXIT_STATUS: dict[int, int] = {signal.SIGINT: 130, signal.SIGTERM: 0, signal.SIGHUP: 0}
"""The exit status of a server that a signal ended (any other signal: 128 + its number)."""

Wake = Callable[[bool], None]
"""What a signal calls while a transport is served: ``wake(first)``, ``first`` true for the
signal that ends serving, false for each later one."""


class _Critical:
    """The main thread's sections that an interrupt must not cut (see :func:`deferred`)."""

    depth = 0
    pending = False


def _interrupt() -> None:
    """Raise ``KeyboardInterrupt`` now, or at the end of the main thread's deferred section."""
    if _Critical.depth:
        _Critical.pending = True
    else:
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A section that an ending signal does not cut: its interrupt comes at the section's end.

    For a write that must be whole (an audit record and its anchor, a journal line and its
    anchor): a signal in the middle of it would leave a log that its next writer refuses.
    Only the main thread is interrupted by signals; elsewhere this changes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _Critical.depth += 1
    try:
        yield
    except BaseException as exc:
        _Critical.depth -= 1
        if _Critical.depth == 0 and _Critical.pending:
            _Critical.pending = False
            raise KeyboardInterrupt from exc
        raise
    _Critical.depth -= 1
    if _Critical.depth == 0 and _Critical.pending:
        _Critical.pending = False
        raise KeyboardInterrupt


class Shutdown:
    """Within ``with Shutdown() as ending:``, every signal of :data:`ENDING` acts as Ctrl-C.

    The first one ends the serving call (``KeyboardInterrupt``, which the caller catches and
    reports with :meth:`interrupted`, or the wake-up of :meth:`waking`); every later one is
    noted (:attr:`later`) and interrupts nothing, so that the clean-up (stop the arm, close
    the operator, remove folders) runs to its end. The previous handlers come back on
    leaving; a Shutdown nested in another hands its signal to the outer one, which then
    treats every further signal as a later one too. Signals belong to the main thread:
    elsewhere this changes nothing.
    """

    def __init__(self, *, ends_process: bool = False) -> None:
        self.ends_process = ends_process
        """Whether leaving ends the process (a command's ``main``): then, once a signal came,
        the ending signals are ignored from leaving up to the process's exit."""
        self.signum: int | None = None
        """The signal that ended serving (``None``: none did)."""
        self.later: list[int] = []
        """The signals that came after it, noted only."""
        self._held = False
        self._signalled = False
        self._wake: Wake | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> Shutdown:
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in ENDING}
        return self

    def _outer(self) -> Shutdown | None:
        """The Shutdown this one is nested in (whose handlers come back on leaving), if any."""
        outer = getattr(self._previous.get(signal.SIGINT), "__self__", None)
        return outer if isinstance(outer, Shutdown) else None

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        outer = self._outer()
        if outer is not None and self.signum is not None:  # the outer one is ending too
            if outer.signum is None:
                outer.signum = self.signum
            else:
                outer.later.append(self.signum)
            outer.later.extend(self.later)
            outer._signalled = outer._signalled or self._signalled
        if self.ends_process and self._signalled and outer is None and self._previous:
            # The process ends now: no signal may cut its exit (atexit, the interpreter's own
            # finalisation, which puts back the default action of a Python handler, not of
            # an ignored signal). SIGKILL still ends it.
            for signum in self._previous:
                signal.signal(signum, signal.SIG_IGN)
            self._previous = {}
            return
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self._signalled = True
        first = self.signum is None
        if first:
            self.signum = signum
        else:
            self.later.append(signum)
        if self._held:
            return
        if self._wake is not None:
            self._wake(first)
        elif first:
            _interrupt()
        # a later signal before hold(): the first one's interrupt is already ending serving

    @contextlib.contextmanager
    def waking(self, wake: Wake) -> Iterator[None]:
        """Within, a signal calls ``wake(first)`` instead of raising ``KeyboardInterrupt``.

        For a transport that ends by a flag or an event of its own (uvicorn's
        ``should_exit``, a thread's wait); a signal that came before is handed to it at once.
        """
        self._wake = wake
        try:
            if self.signum is not None:
                wake(True)
            yield
        finally:
            self._wake = None

    def serve_on_thread(self, run: Callable[[], object], name: str) -> None:
        """Run ``run()`` on a thread of its own until it returns, or until an ending signal
        comes: then return at once, leaving the thread to the end of the process.

        For a transport that no signal can end in time (MCP over stdio: its reader thread
        blocks on stdin until the client writes or closes it). An exception of ``run()`` is
        raised here.
        """
        woken = threading.Event()
        failure: list[BaseException] = []

        def target() -> None:
            try:
                run()
            except BaseException as exc:  # raised again on the main thread
                failure.append(exc)
            finally:
                woken.set()

        with self.waking(lambda first: woken.set()):
            threading.Thread(target=target, name=name, daemon=True).start()
            woken.wait()
        if failure and self.signum is None:
            raise failure[0]

    def interrupted(self) -> None:
        """Serving ended by ``KeyboardInterrupt``: SIGINT, unless another signal came."""
        if self.signum is None:
            self.signum = signal.SIGINT

    def hold(self) -> None:
        """From now on a signal is noted and interrupts nothing (the clean-up runs to its end)."""
        self._held = True

    @property
    def name(self) -> str | None:
        """The ending signal's name (``"SIGTERM"``), ``None`` when none came."""
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """A server's exit status: 0 when no signal ended it, else :data:`EXIT_STATUS`."""
        return 0 if self.signum is None else EXIT_STATUS.get(self.signum, 128 + self.signum)
