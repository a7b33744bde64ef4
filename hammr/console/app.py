"""The console's web app (Starlette): the page, its JSON API and the live stream.

Routes (all need the token; see :mod:`hammr.console.guard`):

- ``GET /``: the page (its script and style inlined: every request needs the token).
- ``GET /api/status``, ``GET /api/audit``, ``GET /api/frame.jpg``: state, audit trail, frame.
- ``GET /api/stream``: server-sent events, one ``state`` event per new frame or step, each
  with the episode's state and the latest frame (JPEG, base64).
- ``POST /api/plan`` ``{command}``, ``/api/edit`` ``{digest, text}``, ``/api/ground``
  ``{digest}``, ``/api/approve`` ``{digest, approver, grounded_digest}``, ``/api/reject``
  ``{digest, reason, approver}``, ``/api/stop`` ``{approver}``, ``/api/scene`` ``{seed}``.

Errors come back as ``{"error": sentence}`` with 400 (bad input), 403 (no access), 409 (a stale
page, a busy robot, or a plan already approved, executing or executed: an approval is used
once) or 500 (a backend fault); nothing changed on any of them.
"""

from __future__ import annotations

import asyncio
import base64
import json
from collections.abc import AsyncIterator, Awaitable, Callable
from importlib import resources
from typing import Any

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from starlette.routing import Route
from starlette.types import ASGIApp, Receive, Scope, Send

from hammr.console.guard import TOKEN_HEADER, AccessGuard
from hammr.console.session import ConflictError, Console
from hammr.errors import HammrError, InvalidInputError
from hammr.operator import ControlError, PlanStateError

__all__ = ["build_app"]

_MAX_BODY = 16_384


class _Guarded:
    """ASGI middleware applying :class:`AccessGuard` to every HTTP request."""

    def __init__(self, app: ASGIApp, guard: AccessGuard) -> None:
        self.app = app
        self.guard = guard

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        request = Request(scope)
        problem = self._problem(request)
        if problem is not None:
            status, text = problem
            await _error(status, text)(scope, receive, send)
            return
        await self.app(scope, receive, send)

    def _problem(self, request: Request) -> tuple[int, str] | None:
        guard = self.guard
        if not guard.host_ok(request.headers.get("host")):
            return 403, "This console answers to its own address only."
        token = request.headers.get(TOKEN_HEADER) or request.query_params.get("token")
        if not guard.token_ok(token):
            return 403, "No access: open the address the server printed, with its token."
        if request.method == "POST":
            if not guard.origin_ok(request.headers.get("origin")):
                return 403, "State changes are accepted from the console's own page only."
            if request.headers.get("content-type", "").split(";")[0] != "application/json":
                return 400, "Send JSON (Content-Type: application/json)."
        elif request.method not in ("GET", "HEAD"):
            return 405, "Only GET and POST are served."
        return None


def _error(status: int, text: str) -> Response:
    return JSONResponse({"error": text}, status_code=status)


async def _body(request: Request) -> dict[str, Any]:
    raw = await request.body()
    if len(raw) > _MAX_BODY:
        raise InvalidInputError("The request is too large.")
    try:
        body = json.loads(raw or b"{}")
    except ValueError as exc:
        raise InvalidInputError(f"The request is not JSON: {exc}.") from None
    if not isinstance(body, dict):
        raise InvalidInputError("The request must be a JSON object.")
    return body


def _text(body: dict[str, Any], key: str, *, optional: bool = False) -> Any:
    value = body.get(key)
    if value is None and optional:
        return None
    if not isinstance(value, str) or not value.strip():
        raise InvalidInputError(f"{key} must be a non-empty string.")
    return value.strip()


Handler = Callable[[Request], Awaitable[Response]]


def _api(fn: Callable[[dict[str, Any]], Any]) -> Handler:
    """A POST endpoint: the JSON body in, the console's answer (or a typed error) out."""

    async def endpoint(request: Request) -> Response:
        try:
            body = await _body(request)
            result = await asyncio.to_thread(fn, body)
        except ConflictError as exc:
            return _error(409, str(exc))
        except ControlError as exc:
            return _error(409, str(exc))
        except PlanStateError as exc:  # already approved, executing or executed
            return _error(409, str(exc))
        except HammrError as exc:
            return _error(400, str(exc))
        except Exception as exc:  # a backend fault: the page says so, never a traceback
            return _error(500, f"The robot backend failed: {type(exc).__name__}: {exc}")
        return JSONResponse(result)

    return endpoint


def _page() -> str:
    """The page with its style and script inlined (no request for either needs a token)."""
    static = resources.files("hammr.console") / "static"
    page = (static / "index.html").read_text(encoding="utf-8")
    style = (static / "style.css").read_text(encoding="utf-8")
    script = (static / "app.js").read_text(encoding="utf-8")
    page = page.replace(
        '<link rel="stylesheet" href="static/style.css">', f"<style>{style}</style>"
    )
    return page.replace('<script src="static/app.js"></script>', f"<script>{script}</script>")


def build_app(console: Console, guard: AccessGuard) -> ASGIApp:
    """The console's ASGI app for ``console``, guarded by ``guard``."""
    page = _page()

    async def index(request: Request) -> Response:
        return HTMLResponse(page, headers={"Cache-Control": "no-store"})

    async def status(request: Request) -> Response:
        return JSONResponse(await asyncio.to_thread(console.status))

    async def audit(request: Request) -> Response:
        return JSONResponse(await asyncio.to_thread(console.audit_trail))

    async def frame(request: Request) -> Response:
        latest = console.live.latest()
        if latest is None:
            return _error(404, "No frame yet: plan a command to lay out its scene.")
        return Response(latest.jpeg, media_type="image/jpeg", headers={"Cache-Control": "no-store"})

    async def stream(request: Request) -> Response:
        async def events() -> AsyncIterator[str]:
            seq, last = -1, ""
            while not await request.is_disconnected():
                latest = await asyncio.to_thread(console.live.wait_newer, seq, 0.5)
                state = console.status()
                text = json.dumps(state["episode"], sort_keys=True)
                if latest is None and text == last:
                    yield ": keep-alive\n\n"
                    continue
                payload: dict[str, Any] = {"status": state}
                if latest is not None:
                    seq = latest.seq
                    payload["frame"] = {
                        "seq": latest.seq,
                        "sim_time": round(latest.sim_time, 3),
                        "jpeg": base64.b64encode(latest.jpeg).decode(),
                    }
                last = text
                yield f"event: state\ndata: {json.dumps(payload)}\n\n"

        return StreamingResponse(
            events(), media_type="text/event-stream", headers={"Cache-Control": "no-store"}
        )

    def scene(body: dict[str, Any]) -> Any:
        seed = body.get("seed")
        if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
            raise InvalidInputError("seed must be a whole number.")
        task = console.status()["task"]
        if task is None:
            raise InvalidInputError("Plan a command first: its task sets the scene.")
        return console.load(task, seed)

    routes = [
        Route("/", index),
        Route("/api/status", status),
        Route("/api/audit", audit),
        Route("/api/frame.jpg", frame),
        Route("/api/stream", stream),
        Route("/api/plan", _api(lambda b: console.propose(_text(b, "command"))), methods=["POST"]),
        Route(
            "/api/edit",
            _api(lambda b: console.edit(_text(b, "digest"), _text(b, "text"))),
            methods=["POST"],
        ),
        Route("/api/ground", _api(lambda b: console.ground(_text(b, "digest"))), methods=["POST"]),
        Route(
            "/api/approve",
            _api(
                lambda b: console.approve(
                    _text(b, "digest"),
                    _text(b, "approver"),
                    _text(b, "grounded_digest", optional=True),
                )
            ),
            methods=["POST"],
        ),
        Route(
            "/api/reject",
            _api(
                lambda b: console.reject(
                    _text(b, "digest"), _text(b, "reason"), _text(b, "approver")
                )
            ),
            methods=["POST"],
        ),
        Route(
            "/api/stop",
            _api(lambda b: console.stop(str(b.get("approver") or ""))),
            methods=["POST"],
        ),
        Route("/api/scene", _api(scene), methods=["POST"]),
    ]
    return _Guarded(Starlette(routes=routes), guard)
