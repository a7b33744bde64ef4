"""``python -m hammr.mcp`` ends on SIGTERM and SIGHUP as on SIGINT: the arm stopped, the
operator closed once, its folders and socket removed, one line on stderr, the documented exit
status; over stdio and over HTTP."""

from __future__ import annotations

import json
import queue
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import server_env
from server_process import EXIT, answering, free_port, lines_of

from hammr.audit import verify


def wait_for(lines: queue.Queue[str], words: str, timeout: float = 60.0) -> str:
    seen = ""
    deadline = time.monotonic() + timeout
    while words not in seen:
        line = lines.get(timeout=max(0.1, deadline - time.monotonic()))
        assert line, f"the server ended before saying {words!r}: {seen}"
        seen += line
    return seen


ENDING = [signal.SIGTERM, signal.SIGHUP, signal.SIGINT, signal.SIGQUIT, signal.SIGUSR1]
"""SIGQUIT (Ctrl-\\) and SIGUSR1 (no meaning of hammr's) end it as Ctrl-C too: 128 + n."""


@pytest.mark.parametrize("signum", ENDING, ids=str)
@pytest.mark.parametrize("transport", ["stdio", "http"])
def test_a_signal_shuts_the_server_down_like_ctrl_c(
    tmp_path: Path, transport: str, signum: signal.Signals
) -> None:
    audit = tmp_path / "audit.jsonl"
    temp = tmp_path / "tmp"
    temp.mkdir()
    sock = tmp_path / "op.sock"
    args = [sys.executable, "-m", "hammr.mcp", "--backend", "operator_stub:robot"]
    args += ["--audit", str(audit), "--operator-socket", str(sock)]
    port = free_port()
    if transport == "http":
        args += ["--http", "--port", str(port), "--token", "test-token-0123456789abcdef"]
    env = {**server_env(), "TMPDIR": str(temp)}
    proc = subprocess.Popen(
        args, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        assert proc.stderr is not None
        err = lines_of(line.decode() for line in proc.stderr)
        wait_for(err, "bearer token" if transport == "http" else "audit log")
        if transport == "http":
            answering(port)
        assert [p.name for p in temp.iterdir()], "the server keeps its arrays in a folder"
        assert sock.exists()
        proc.send_signal(signum)
        status = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    rest = []
    while (line := err.get(timeout=10)) != "":
        rest.append(line)
    assert status == EXIT.get(signum, 128 + signum), (status, rest)
    assert len(rest) == 1 and signum.name in rest[0], rest  # one line, naming the signal
    assert "Traceback" not in "".join(rest)
    events = [json.loads(line)["event"] for line in audit.read_text().splitlines()]
    assert events.count("operator.closed") == 1 and events[-1] == "operator.closed", events
    assert "stop" in events
    assert verify(audit).ok
    assert list(temp.iterdir()) == [], "the camera-array folder is removed"
    assert not sock.exists(), "the operator socket is removed"


@pytest.mark.parametrize(
    ("first", "second"),
    [(signal.SIGTERM, signal.SIGINT), (signal.SIGINT, signal.SIGINT)],
    ids=str,
)
@pytest.mark.parametrize("transport", ["stdio", "http"])
def test_a_second_signal_is_noted_not_a_traceback(
    tmp_path: Path, transport: str, first: signal.Signals, second: signal.Signals
) -> None:
    audit = tmp_path / "audit.jsonl"
    args = [sys.executable, "-m", "hammr.mcp", "--backend", "operator_stub:robot"]
    args += ["--audit", str(audit)]
    port = free_port()
    if transport == "http":
        args += ["--http", "--port", str(port), "--token", "test-token-0123456789abcdef"]
    proc = subprocess.Popen(
        args, env=server_env(), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        assert proc.stderr is not None
        err = lines_of(line.decode() for line in proc.stderr)
        wait_for(err, "bearer token" if transport == "http" else "audit log")
        if transport == "http":
            answering(port)
        proc.send_signal(first)
        time.sleep(0.05)  # a double Ctrl-C, or a service manager's SIGTERM and then a Ctrl-C
        proc.send_signal(second)
        status = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    rest = []
    while (line := err.get(timeout=10)) != "":
        rest.append(line)
    assert "Traceback" not in "".join(rest) and "Error" not in "".join(rest), rest
    assert len(rest) == 1 and first.name in rest[0], rest
    assert status == EXIT[first], (status, rest)
    events = [json.loads(line)["event"] for line in audit.read_text().splitlines()]
    assert events.count("operator.closed") == 1 and events[-1] == "operator.closed", events
    assert "stop" in events
    assert verify(audit).ok
