"""A loopback OpenAI-compatible chat-completions server for offline tests.

Standard library only. It listens on 127.0.0.1 on a free port, answers ``POST
.../chat/completions`` with scripted replies, and records every request it saw, so tests can count
retries and read the prompt the client sent. Nothing here reaches the network.
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

__all__ = ["Reply", "StubServer", "chat_body"]


def chat_body(content: str, *, model: str = "stub-model") -> bytes:
    """Return an OpenAI chat-completion JSON body whose one choice says ``content``."""
    body = {
        "id": "chatcmpl-stub",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "finish_reason": "stop",
            }
        ],
        "usage": {"prompt_tokens": 42, "completion_tokens": 7, "total_tokens": 49},
    }
    return json.dumps(body).encode()


@dataclass(frozen=True)
class Reply:
    """One scripted answer: HTTP status, raw body bytes, and a delay in seconds before sending."""

    status: int = 200
    body: bytes = b""
    delay_s: float = 0.0
    content_type: str = "application/json"

    @classmethod
    def content(cls, text: str, *, delay_s: float = 0.0) -> Reply:
        """A 200 reply whose assistant message is ``text``."""
        return cls(status=200, body=chat_body(text), delay_s=delay_s)

    @classmethod
    def error(cls, status: int, message: str = "stub error") -> Reply:
        """An OpenAI-style error reply with the given HTTP status."""
        payload = {"error": {"message": message, "type": "stub_error", "code": str(status)}}
        return cls(status=status, body=json.dumps(payload).encode())


@dataclass
class StubServer:
    """A threaded loopback server; script replies with :meth:`queue`, read :attr:`requests`.

    When the queue is empty the server answers with :attr:`default`.
    """

    default: Reply = field(default_factory=lambda: Reply.content("{}"))
    requests: list[dict[str, Any]] = field(default_factory=list)
    _queue: deque[Reply] = field(default_factory=deque)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _server: ThreadingHTTPServer | None = None
    _thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        assert self._server is not None, "server not started"
        return int(self._server.server_address[1])

    @property
    def api_base(self) -> str:
        """The base URL an OpenAI-compatible client takes (``http://127.0.0.1:PORT/v1``)."""
        return f"http://127.0.0.1:{self.port}/v1"

    def queue(self, *replies: Reply) -> None:
        """Append replies, answered in order, one per request."""
        with self._lock:
            self._queue.extend(replies)

    def reset(self) -> None:
        """Forget the queued replies and the recorded requests."""
        with self._lock:
            self._queue.clear()
            self.requests.clear()

    def _next(self, record: dict[str, Any]) -> Reply:
        with self._lock:
            self.requests.append(record)
            return self._queue.popleft() if self._queue else self.default

    def start(self) -> StubServer:
        stub = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                raw = self.rfile.read(length)
                try:
                    payload: Any = json.loads(raw or b"null")
                except json.JSONDecodeError:
                    payload = None
                record = {
                    "path": self.path,
                    "json": payload,
                    "authorization": self.headers.get("Authorization"),
                }
                if not self.path.rstrip("/").endswith("/chat/completions"):
                    reply = Reply.error(404, f"no route {self.path}")
                    with stub._lock:
                        stub.requests.append(record)
                else:
                    reply = stub._next(record)
                if reply.delay_s > 0:
                    time.sleep(reply.delay_s)
                try:
                    self.send_response(reply.status)
                    self.send_header("Content-Type", reply.content_type)
                    self.send_header("Content-Length", str(len(reply.body)))
                    self.end_headers()
                    self.wfile.write(reply.body)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (a timeout test); nothing to answer

            def log_message(self, format: str, *args: Any) -> None:
                return  # keep test output quiet

        self._server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
