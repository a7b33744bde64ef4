"""``hammr serve`` ends on SIGTERM and SIGHUP as on SIGINT: the arm stopped, the operator
closed once (uvicorn's own handlers notwithstanding), one line on stderr, the documented exit
status."""

from __future__ import annotations

import json
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hammr.audit import verify

ROOT = Path(__file__).resolve().parents[2]

EXIT = {signal.SIGINT: 130, signal.SIGTERM: 0, signal.SIGHUP: 0}
"""The exit status of a server ended by each signal (docs/approval.md)."""


def lines_of(stream) -> queue.Queue[str]:
    """The lines of ``stream`` as they come, read on a thread (so that every wait is bounded)."""
    lines: queue.Queue[str] = queue.Queue()

    def pump() -> None:
        for line in stream:
            lines.put(line)
        lines.put("")

    threading.Thread(target=pump, daemon=True).start()
    return lines


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def answering(port: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise AssertionError(f"nothing listens on port {port}")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_shuts_the_console_down_like_ctrl_c(tmp_path: Path, signum: signal.Signals):
    audit = tmp_path / "audit.jsonl"
    port = free_port()
    code = "import sys; from hammr.cli import main; sys.exit(main(sys.argv[1:]))"
    args = [sys.executable, "-c", code, "serve", "--port", str(port), "--audit", str(audit)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [*args, "--pace", "0"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        assert proc.stderr is not None and proc.stdout is not None
        err = lines_of(line.decode() for line in proc.stderr)
        answering(port)
        proc.send_signal(signum)
        status = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    said = []
    while (line := err.get(timeout=10)) != "":
        said.append(line)
    rest = [line for line in said if "audit log" not in line or signum.name in line]
    assert status == EXIT[signum], (status, said)
    assert len(rest) == 1 and signum.name in rest[0], said  # one line, naming the signal
    events = [json.loads(line)["event"] for line in audit.read_text().splitlines()]
    assert events.count("operator.closed") == 1 and events[-1] == "operator.closed", events
    assert "stop" in events
    assert verify(audit).ok
