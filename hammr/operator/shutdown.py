"""How a server that holds a robot ends: every ending signal as Ctrl-C (:mod:`hammr.shutdown`).

:class:`~hammr.shutdown.Shutdown` (here as before) hands the first ending signal to the
transport's own end and makes every later one a note; :func:`serve_http` serves HTTP with
uvicorn under it, the shutdown bounded so that no open connection keeps the arm from being
stopped.
"""

from __future__ import annotations

from typing import Any

from hammr.errors import InvalidInputError
from hammr.shutdown import ENDING, EXIT_STATUS, Shutdown

__all__ = ["ENDING", "EXIT_STATUS", "REQUEST_GRACE_S", "STREAM_GRACE_S", "Shutdown", "serve_http"]

STREAM_GRACE_S = 1.0
"""Seconds a connection whose response is still streaming is left open after the first
signal, before it is closed (a later signal closes it at once)."""

REQUEST_GRACE_S = 10.0
"""Seconds the requests under way get to be answered after the first signal."""


def serve_http(app: Any, host: str, port: int, ending: Shutdown | None = None) -> None:
    """Serve the ASGI ``app`` with uvicorn on ``host:port`` until a signal ends it.

    The signals are ``ending``'s, never uvicorn's, and none reaches asyncio's runner, so none
    prints a traceback. The first starts uvicorn's graceful shutdown: no new connection, the
    requests under way answered; a response that never ends by itself (the console's live
    stream, an MCP event stream) has its connection closed after :data:`STREAM_GRACE_S`, or at
    once on a later signal, so that no open browser keeps the arm from being stopped; a
    request still unanswered after :data:`REQUEST_GRACE_S` is cancelled. Without ``ending``,
    one is made here and an ending signal reaches the caller as ``KeyboardInterrupt`` after the
    shutdown. With it, this returns and ``ending.signum`` tells the signal; the caller then
    stops the arm and closes the operator.

    Raises:
        InvalidInputError: the server could not start (the port is taken, say).
    """
    if ending is None:
        with Shutdown() as own:
            serve_http(app, host, port, own)
        if own.signum is not None:
            raise KeyboardInterrupt
        return
    from hammr.operator.http_server import SignalledServer

    server = SignalledServer(
        app, host, port, stream_grace_s=STREAM_GRACE_S, request_grace_s=REQUEST_GRACE_S
    )
    with ending.waking(server.wake):
        server.run()
    if not server.started and ending.signum is None:
        raise InvalidInputError(
            f"Could not serve on {host}:{port} (see the message above); is another server "
            "using that port? Choose another with --port."
        )
