"""Streamable HTTP: loopback only, and no request gets through without the bearer token."""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator

import pytest
from conftest import server_env

from hammr.errors import HammrError
from hammr.mcp import McpBackend
from hammr.mcp.cli import main

TOKEN = "test-token-0123456789abcdef"
HELLO = json.dumps({"jsonrpc": "2.0", "id": 1, "method": "tools/list"}).encode()


@contextlib.contextmanager
def _serving(audit_file) -> Iterator[str]:
    """A ``--http`` server on a free loopback port; yields its URL."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    args = ["-m", "hammr.mcp", "--http", "--port", str(port), "--token", TOKEN]
    args += ["--backend", "operator_stub:robot"]
    proc = subprocess.Popen(
        [sys.executable, *args, "--audit", str(audit_file)],
        env=server_env(),
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stderr is not None
        banner = ""
        while "bearer token" not in banner:
            line = proc.stderr.readline()
            assert line, f"the server stopped: {banner}"
            banner += line
        assert f"http://127.0.0.1:{port}/mcp" in banner and TOKEN in banner
        url = f"http://127.0.0.1:{port}/mcp"
        assert _status(url, HELLO, {}) == 401  # answering (once uvicorn has bound the port)
        yield url
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_http_needs_the_token(audit_file):
    with _serving(audit_file) as url:
        for headers in ({}, {"Authorization": "Bearer wrong-token-0123456789"}):
            assert _status(url, HELLO, headers) == 401
        with McpBackend.http(url, TOKEN) as backend:
            assert "front" in backend.cameras()


def test_ending_a_session_gives_up_the_robot(audit_file):
    with _serving(audit_file) as url:
        # load_task takes the robot for the session (the stub robot then refuses to load)
        with McpBackend.http(url, TOKEN) as first, pytest.raises(HammrError, match="stands"):
            first.load_task("reach_target")
        with McpBackend.http(url, TOKEN) as second, pytest.raises(HammrError) as refused:
            second.load_task("reach_target")
        assert "stands still" in str(refused.value), refused.value  # not "controlled by"
    released = [json.loads(line) for line in audit_file.read_text().splitlines()]
    assert any(r.get("event") == "control.released" for r in released)


def test_http_listens_on_loopback_only(capsys):
    assert main(["--http", "--host", "0.0.0.0"]) == 2
    assert "loopback" in capsys.readouterr().err


def _status(url: str, body: bytes, headers: dict[str, str]) -> int:
    """The HTTP status of a POST (retried while uvicorn is still binding the port)."""
    request = urllib.request.Request(
        url, data=body, headers={"Content-Type": "application/json", **headers}
    )
    for _ in range(100):
        try:
            with urllib.request.urlopen(request, timeout=10) as answer:
                return int(answer.status)
        except urllib.error.HTTPError as refused:
            return int(refused.code)
        except urllib.error.URLError:
            time.sleep(0.1)
    raise AssertionError("the server never answered")
