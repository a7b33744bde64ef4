"""A uvicorn server whose signals belong to :class:`hammr.operator.shutdown.Shutdown`.

uvicorn's own handlers would swallow the first SIGINT or SIGTERM, turn a second SIGINT into a
forced exit that skips the application's shutdown, and raise the signals again afterwards
(asyncio then prints tracebacks). Here a signal only calls :meth:`SignalledServer.wake`; the
graceful shutdown is bounded: a response that streams forever does not hold the process.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Iterator
from typing import Any

import uvicorn

__all__ = ["SignalledServer"]


class SignalledServer(uvicorn.Server):
    """uvicorn's server for ``app`` on ``host:port``, ended by :meth:`wake` only.

    Args:
        stream_grace_s: seconds, after shutdown begins, before the connections still open
            (a response that is still streaming) are closed; a second :meth:`wake` closes
            them at once.
        request_grace_s: seconds the requests under way get before they are cancelled.
    """

    def __init__(
        self, app: Any, host: str, port: int, *, stream_grace_s: float, request_grace_s: float
    ) -> None:
        config = uvicorn.Config(
            app,
            host=host,
            port=port,
            log_level="warning",
            timeout_graceful_shutdown=max(1, round(request_grace_s)),
        )
        super().__init__(config)
        self.stream_grace_s = stream_grace_s
        self._hurry = False

    def wake(self, first: bool) -> None:
        """A signal came: the first begins the shutdown, a later one hurries it."""
        if first:
            self.should_exit = True
        else:
            self._hurry = True

    @contextlib.contextmanager
    def capture_signals(self) -> Iterator[None]:
        """No handlers of uvicorn's own: the signals are the caller's Shutdown's."""
        yield

    async def shutdown(self, sockets: list[Any] | None = None) -> None:
        """uvicorn's graceful shutdown, with the streaming connections closed in time."""
        closer = asyncio.ensure_future(self._close_streams())
        try:
            await super().shutdown(sockets)
        finally:
            closer.cancel()

    async def _close_streams(self) -> None:
        end = time.monotonic() + self.stream_grace_s
        while not self._hurry and time.monotonic() < end:
            await asyncio.sleep(0.05)
        for connection in list(self.server_state.connections):
            transport = getattr(connection, "transport", None)
            if transport is not None:  # the response sees its client gone and ends
                transport.close()
