"""``hammr serve`` ends on SIGTERM and SIGHUP as on SIGINT: the arm stopped, the operator
closed once (uvicorn's own handlers notwithstanding), one line on stderr, the documented exit
status."""

from __future__ import annotations

import http.client
import json
import os
import queue
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from server_process import EXIT, answering, free_port, lines_of

from hammr.audit import verify

ROOT = Path(__file__).resolve().parents[2]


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


def start_console(audit: Path, port: int) -> subprocess.Popen[bytes]:
    code = "import sys; from hammr.cli import main; sys.exit(main(sys.argv[1:]))"
    args = [sys.executable, "-c", code, "serve", "--port", str(port), "--audit", str(audit)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [*args, "--pace", "0"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )


def ended(proc: subprocess.Popen[bytes], err: queue.Queue[str]) -> tuple[int, list[str]]:
    """The exit status (bounded wait) and the stderr lines, the audit log's line left out."""
    try:
        status = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    said = []
    while (line := err.get(timeout=10)) != "":
        said.append(line)
    return status, said


def closed_once(audit: Path) -> list[str]:
    events = [json.loads(line)["event"] for line in audit.read_text().splitlines()]
    assert events.count("operator.closed") == 1 and events[-1] == "operator.closed", events
    assert "stop" in events
    assert verify(audit).ok
    return events


@pytest.mark.parametrize(
    ("first", "second"),
    [
        (signal.SIGTERM, signal.SIGINT),
        (signal.SIGINT, signal.SIGINT),
        (signal.SIGHUP, signal.SIGQUIT),
    ],
    ids=lambda s: s.name,
)
def test_a_second_signal_is_noted_not_a_traceback(
    tmp_path: Path, first: signal.Signals, second: signal.Signals
) -> None:
    audit, port = tmp_path / "audit.jsonl", free_port()
    proc = start_console(audit, port)
    assert proc.stderr is not None
    err = lines_of(line.decode() for line in proc.stderr)
    answering(port)
    proc.send_signal(first)
    time.sleep(0.05)  # a second Ctrl-C, or a service manager's SIGTERM followed by one
    proc.send_signal(second)
    status, said = ended(proc, err)
    rest = [line for line in said if "audit log" not in line or first.name in line]
    assert "Traceback" not in "".join(said) and "Error" not in "".join(said), said
    assert len(rest) == 1 and first.name in rest[0], said
    assert status == EXIT.get(first, 128 + first), (status, said)
    closed_once(audit)


def post(base: str, token: str, path: str, body: dict[str, object]) -> dict[str, object]:
    from hammr.console.guard import TOKEN_HEADER

    request = urllib.request.Request(
        base + path,
        data=json.dumps(body).encode(),
        method="POST",
        headers={"Content-Type": "application/json", "Origin": base, TOKEN_HEADER: token},
    )
    with urllib.request.urlopen(request, timeout=60) as reply:
        return json.loads(reply.read())


@pytest.mark.parametrize(
    "signum", [signal.SIGTERM, signal.SIGQUIT, signal.SIGUSR1, signal.SIGUSR2], ids=str
)
def test_any_ending_signal_during_an_execution_watched_live_stops_the_arm(
    tmp_path: Path, signum: signal.Signals
) -> None:
    """SIGQUIT (Ctrl-\\), SIGUSR1 and SIGUSR2 would kill the process where it stands; and an
    open live stream (a browser watching) must not hold the shutdown before the arm stops."""
    from hammr.console.guard import TOKEN_HEADER

    audit, port = tmp_path / "audit.jsonl", free_port()
    proc = start_console(audit, port)
    assert proc.stderr is not None and proc.stdout is not None
    err = lines_of(line.decode() for line in proc.stderr)
    out = lines_of(line.decode() for line in proc.stdout)
    url = ""
    while "open " not in url:
        url = out.get(timeout=120)
        assert url, "the console ended before printing its address"
    token = url.split("token=")[1].split("&")[0] if "token=" in url else url.rsplit("#", 1)[-1]
    token = token.strip()
    answering(port)
    base = f"http://127.0.0.1:{port}"
    stream = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    stream.request("GET", "/api/stream", headers={TOKEN_HEADER: token, "Origin": base})
    assert stream.getresponse().status == 200  # left open, as a browser's page does
    plan = post(base, token, "/api/plan", {"command": "pick up the red block"})
    digest = plan.get("digest") or plan["plan"]["digest"]  # type: ignore[index]
    post(base, token, "/api/approve", {"digest": digest, "approver": "alice"})
    deadline = time.monotonic() + 60
    while "execution_started" not in audit.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signum)
    status, said = ended(proc, err)
    stream.close()
    rest = [line for line in said if "audit log" not in line or signum.name in line]
    assert len(rest) == 1 and signum.name in rest[0], said
    assert status == EXIT.get(signum, 128 + signum), (status, said)
    events = closed_once(audit)
    assert "execution_started" in events
    assert "execution_finished" in events or "execution_halted" in events, events
