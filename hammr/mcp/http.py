"""Streamable HTTP on a loopback address, every request needing the bearer token.

The token is drawn at start (or given) and printed for the operator to hand to the client; a
request without ``Authorization: Bearer <token>`` gets 401 and reaches nothing. A client that
ends its session (``DELETE`` with its ``mcp-session-id``) gives up the robot it controlled
(:class:`SessionEnd`).
"""

from __future__ import annotations

import hmac
import ipaddress
import json
from collections.abc import Callable
from typing import Any

from hammr.errors import InvalidInputError

__all__ = ["BearerToken", "SessionEnd", "check_loopback"]


def check_loopback(host: str) -> str:
    """``host`` if it is a loopback address (or ``localhost``); InvalidInputError otherwise."""
    if host == "localhost":
        return host
    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise InvalidInputError(
            f"The MCP server listens on loopback addresses only (127.0.0.1, ::1, localhost), "
            f"not {host!r}; reach it from elsewhere through an SSH tunnel."
        )
    return host


class BearerToken:
    """ASGI middleware: pass requests carrying the token, answer 401 to all others."""

    def __init__(self, app: Any, token: str) -> None:
        if len(token) < 16:
            raise InvalidInputError("The bearer token must be at least 16 characters.")
        self.app = app
        self._expected = f"Bearer {token}".encode()

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] != "http":  # lifespan events pass through
            await self.app(scope, receive, send)
            return
        given = dict(scope.get("headers") or []).get(b"authorization", b"")
        if hmac.compare_digest(given, self._expected):
            await self.app(scope, receive, send)
            return
        body = json.dumps({"error": "unauthorized: send Authorization: Bearer <token>"}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": 401,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"www-authenticate", b"Bearer"),
                    (b"content-length", str(len(body)).encode()),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})


class SessionEnd:
    """ASGI middleware: when a ``DELETE`` ending an MCP session succeeds, ``ended(session_id)``
    is called (the server then releases the robot that session controlled)."""

    def __init__(self, app: Any, ended: Callable[[str], object]) -> None:
        self.app = app
        self._ended = ended

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        session = dict(scope.get("headers") or []).get(b"mcp-session-id")
        if scope["type"] != "http" or scope.get("method") != "DELETE" or not session:
            await self.app(scope, receive, send)
            return
        status: list[int] = []

        async def watch(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                status.append(int(message["status"]))
            await send(message)

        await self.app(scope, receive, watch)
        if status and status[0] < 400:
            self._ended(session.decode("latin-1"))
