"""The console's web app (Starlette): the page, its JSON API and the live stream.

Routes (all need the token; see :mod:`hammr.console.guard`):

- ``GET /``: the page (its script and style inlined: every request needs the token).
- ``GET /api/status``, ``GET /api/audit``, ``GET /api/frame.jpg``: state, audit trail, frame.
- ``GET /api/stream``: server-sent events, one ``state`` event per new frame or step, each
  with the episode's state and the latest frame (JPEG, base64).
- ``POST /api/plan`` ``{command}``, ``/api/edit`` ``{digest, text}``, ``/api/ground``
  ``{digest}``, ``/api/approve`` ``{digest, approver, grounded_digest}``, ``/api/reject``
  ``{digest, reason, approver}``, ``/api/stop`` ``{approver}``, ``/api/scene`` ``{seed}``.

Every POST body must be JSON (``Content-Type: application/json``), but a stop's: a stop with the
token and the page's Origin stops the arm whatever its body, then says what was wrong with it.

Errors come back as ``{"error": sentence}`` with 400 (bad input), 403 (no access), 409 (a stale
page, a busy robot, or a plan already approved, executing or executed: an approval is used
once) or 500 (a backend fault); nothing changed on any of them.
"""

from __future__ import annotations

import asyncio
import base64
import functools
import json
from collections.abc import AsyncIterator, Awaitable, Callable
from importlib import resources
from typing import Any

from pydantic import ValidationError
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from starlette.routing import Route
from starlette.types import ASGIApp, Receive, Scope, Send

from hammr.console.guard import TOKEN_HEADER, AccessGuard
from hammr.console.session import ConflictError, Console
from hammr.errors import HammrError, InputTooLargeError, InvalidInputError
from hammr.operator import ControlError, PlanStateError, limits

__all__ = ["STOP_PATH", "build_app"]

STOP_PATH = "/api/stop"
"""The stop route: with the token and the page's Origin it stops the arm whatever the request's
method (but GET and HEAD, which change nothing), body or content type."""

_STOP_METHODS = ["POST", "PUT", "PATCH", "DELETE"]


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
        if request.method in ("GET", "HEAD"):
            return None
        if not guard.origin_ok(request.headers.get("origin")):
            return 403, "State changes are accepted from the console's own page only."
        if request.method != "POST" and request.url.path != STOP_PATH:
            return 405, "Only GET and POST are served."  # a stop is never refused: any method
        return None


def _error(status: int, text: str) -> Response:
    return JSONResponse({"error": text}, status_code=status)


async def _body(request: Request) -> dict[str, Any]:
    """The request's JSON object, read no further than :data:`limits.MAX_BODY_BYTES`; a body
    not declared as JSON (``Content-Type: application/json``) is refused unread."""
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind != "application/json":
        raise InvalidInputError("Send JSON (Content-Type: application/json).")
    too_large = InputTooLargeError(
        f"The request is too large: at most {limits.MAX_BODY_BYTES} bytes are accepted."
    )
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > limits.MAX_BODY_BYTES:
        raise too_large
    raw = bytearray()
    async for chunk in request.stream():
        raw += chunk
        if len(raw) > limits.MAX_BODY_BYTES:
            raise too_large
    body = limits.parse_json(bytes(raw) or b"{}")
    if not isinstance(body, dict):
        raise InvalidInputError("The request must be a JSON object.")
    return body


Check = Callable[[object, str], Any]
"""A validator of :mod:`hammr.operator.limits`: (value, field name) -> the value to use."""


def _fields(
    body: dict[str, Any], required: dict[str, Check], optional: dict[str, Check] | None = None
) -> dict[str, Any]:
    """The body's fields, each checked; a missing required field, an unknown field or a bad
    value is an InvalidInputError naming the field (an optional field absent or ``null`` is
    ``None``)."""
    optional = optional or {}
    unknown = sorted(set(body) - set(required) - set(optional))
    if unknown:
        takes = ", ".join([*required, *optional]) or "no fields"
        names = ", ".join(repr(k[:40]) for k in unknown[:4])
        raise InvalidInputError(f"Unknown field {names}; this request takes {takes}.")
    values: dict[str, Any] = {}
    for key, check in required.items():
        if body.get(key) is None:
            raise InvalidInputError(f"{key} is required.")
        values[key] = check(body[key], key)
    for key, check in optional.items():
        values[key] = None if body.get(key) is None else check(body[key], key)
    return values


Handler = Callable[[Request], Awaitable[Response]]


def _api(
    fn: Callable[[dict[str, Any]], Any],
    required: dict[str, Check],
    optional: dict[str, Check] | None = None,
    *,
    bad_input: Callable[[InvalidInputError], Any] | None = None,
) -> Handler:
    """A POST endpoint: the JSON body in, checked field by field before anything runs (bad
    input: 400, a body too large: 413), the console's answer (or a typed error) out.

    ``bad_input`` (for what is never refused: a stop) runs instead of ``fn`` when the body is
    bad; it raises the error the caller gets."""

    async def endpoint(request: Request) -> Response:
        run = fn
        try:
            values = _fields(await _body(request), required, optional)
        except InvalidInputError as exc:
            if bad_input is None:
                return _error(413 if isinstance(exc, InputTooLargeError) else 400, str(exc))
            values, run = {}, functools.partial(_instead, bad_input, exc)
        try:
            result = await asyncio.to_thread(run, values)
        except ConflictError as exc:
            return _error(409, str(exc))
        except ControlError as exc:
            return _error(409, str(exc))
        except PlanStateError as exc:  # already approved, executing or executed
            return _error(409, str(exc))
        except InputTooLargeError as exc:
            return _error(413, str(exc))
        except HammrError as exc:
            return _error(400, str(exc))
        except ValidationError as exc:  # hammr's own models refusing what the caller sent
            return _error(400, str(limits.input_error(exc)))
        except Exception as exc:  # a backend fault: the page says so, never a traceback
            return _error(500, f"The robot backend failed: {type(exc).__name__}: {exc}")
        return JSONResponse(result)

    return endpoint


def _stopper(value: object, key: str) -> str | None:
    """A stop's name: empty means the console's operator (the page's field left blank)."""
    if isinstance(value, str) and not value.strip():
        return None
    return limits.name(value, key)


def _instead(
    bad_input: Callable[[InvalidInputError], Any], problem: InvalidInputError, _: object
) -> Any:
    return bad_input(problem)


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

    def scene(values: dict[str, Any]) -> Any:
        task = console.status()["task"]
        if task is None:
            raise InvalidInputError("Plan a command first: its task sets the scene.")
        return console.load(task, values["seed"])

    def stop_badly_asked(problem: InvalidInputError) -> Any:
        """A stop is never refused: a malformed request stops the arm too (recorded under the
        console's operator name), then hears what was wrong with it."""
        console.stop("")
        raise type(problem)(f"The arm was stopped (recorded as {console.operator_name}); {problem}")

    digest, name = limits.digest, limits.name
    routes = [
        Route("/", index),
        Route("/api/status", status),
        Route("/api/audit", audit),
        Route("/api/frame.jpg", frame),
        Route("/api/stream", stream),
        Route(
            "/api/plan",
            _api(lambda v: console.propose(v["command"]), {"command": limits.command}),
            methods=["POST"],
        ),
        Route(
            "/api/edit",
            _api(
                lambda v: console.edit(v["digest"], v["text"]),
                {"digest": digest, "text": limits.edit_text},
            ),
            methods=["POST"],
        ),
        Route(
            "/api/ground",
            _api(lambda v: console.ground(v["digest"]), {"digest": digest}),
            methods=["POST"],
        ),
        Route(
            "/api/approve",
            _api(
                lambda v: console.approve(v["digest"], v["approver"], v["grounded_digest"]),
                {"digest": digest, "approver": name},
                {"grounded_digest": digest},
            ),
            methods=["POST"],
        ),
        Route(
            "/api/reject",
            _api(
                lambda v: console.reject(v["digest"], v["reason"], v["approver"]),
                {"digest": digest, "reason": limits.reason, "approver": name},
            ),
            methods=["POST"],
        ),
        Route(
            STOP_PATH,
            _api(
                lambda v: console.stop(v["approver"] or ""),
                {},
                {"approver": _stopper},
                bad_input=stop_badly_asked,
            ),
            methods=_STOP_METHODS,
        ),
        Route("/api/scene", _api(scene, {}, {"seed": limits.seed}), methods=["POST"]),
    ]
    return _Guarded(Starlette(routes=routes), guard)
