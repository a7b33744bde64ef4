"""The operator's socket refuses what is not a request: a line too long, JSON too deep, a
number where a name or a digest belongs; it answers with a sentence, changes nothing and goes
on serving."""

from __future__ import annotations

import json
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from test_operator import ScriptedRobot, events, make

from hammr.operator import Operator
from hammr.operator.channel import OperatorChannel, ask

LONG = "a" * 10_000


@pytest.fixture
def served(tmp_path: Path) -> Iterator[tuple[Operator, Path, str]]:
    op = make(ScriptedRobot(), tmp_path)
    path = tmp_path / "op.sock"
    channel = OperatorChannel(op, path)
    digest = op.propose("client", "reach the red target").plan.digest
    try:
        yield op, path, digest
    finally:
        channel.close()
        op.close()


def send(path: Path, payload: bytes) -> list[dict[str, Any]]:
    """Every answer to ``payload`` until the server closes or is silent (bounded wait)."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
        conn.settimeout(10)
        conn.connect(str(path))
        conn.sendall(payload)
        conn.shutdown(socket.SHUT_WR)
        raw = b""
        while chunk := conn.recv(65536):
            raw += chunk
    return [json.loads(line) for line in raw.splitlines()]


def request(command: object, args: object, operator: object = "alice", **extra: object) -> bytes:
    return json.dumps({"command": command, "args": args, "operator": operator, **extra}).encode()


def unchanged(op: Operator, tmp_path: Path, digest: str, before: int) -> None:
    assert op.plans.get(digest).status == "awaiting_approval"
    assert len(events(tmp_path)) == before


def test_a_line_too_long_is_refused_and_the_channel_serves_on(served, tmp_path: Path) -> None:
    op, path, digest = served
    before = len(events(tmp_path))
    for payload in (b"x" * 200_000 + b"\n", request("approve", [digest], LONG * 10) + b"\n"):
        (answer,) = send(path, payload)
        assert answer["ok"] is False and "too large" in answer["error"]
    # the connection serves on after an over-long line: its rest is skipped, not read as a request
    answers = send(path, b"y" * 50_000 + b"\n" + request("pending", []) + b"\n")
    assert [a["ok"] for a in answers] == [False, True] and digest in answers[1]["text"]
    unchanged(op, tmp_path, digest, before)
    assert digest in ask(path, "pending", operator="alice")["text"]


@pytest.mark.parametrize("depth", [20, 1000, 5000])
def test_json_too_deep_is_refused(served, tmp_path: Path, depth: int) -> None:
    op, path, digest = served
    before = len(events(tmp_path))
    deep = "[" * depth + "]" * depth
    line = f'{{"command": "approve", "args": {deep}, "operator": "alice"}}\n'.encode()
    (answer,) = send(path, line)
    assert answer["ok"] is False and "nested too deeply" in answer["error"]
    unchanged(op, tmp_path, digest, before)
    assert ask(path, "pending", operator="alice")["ok"]


@pytest.mark.parametrize(
    ("fields", "words"),
    [
        (("approve", "DIGEST", "alice"), "args"),
        (("approve", [5], "alice"), "digest"),
        (("approve", [None], "alice"), "digest"),
        (("approve", [["DIGEST"]], "alice"), "digest"),
        (("approve", ["DIGEST"], 5), "operator"),
        (("approve", ["DIGEST"], None), "operator"),
        (("approve", ["DIGEST"], ["alice"]), "operator"),
        (("approve", ["DIGEST"], LONG), "operator"),
        (("approve", ["DIGEST"], "alice\nbob"), "operator"),
        (("approve", ["DIGEST"], "ali\u202ece"), "operator"),
        (("approve", ["Z" * 5000], "alice"), "digest"),
        (("reject", ["DIGEST", LONG], "alice"), "reason"),
        (("reject", ["DIGEST", 5], "alice"), "reason"),
        (("reject", ["DIGEST", "no\x00"], "alice"), "reason"),
        ((5, ["DIGEST"], "alice"), "command"),
        ((["approve"], ["DIGEST"], "alice"), "command"),
        (("approve", {"digest": "DIGEST"}, "alice"), "args"),
    ],
)
def test_wrong_types_and_sizes_are_refused_not_coerced(
    served, tmp_path: Path, fields: tuple[object, object, object], words: str
) -> None:
    op, path, digest = served
    before = len(events(tmp_path))
    command, args, operator = json.loads(json.dumps(fields).replace("DIGEST", digest))
    (answer,) = send(path, request(command, args, operator) + b"\n")
    assert answer["ok"] is False and words in answer["error"], answer
    assert "ZZZZ" not in answer["error"] and len(answer["error"]) < 1_000
    unchanged(op, tmp_path, digest, before)


@pytest.mark.parametrize(
    "line",
    [
        b'{"command": "approve", "args": ["D"], "operator": "alice", "operator": "mallory"}',
        b'{"command": "approve", "args": ["D"], "operator": "alice", "as": "mallory"}',
        b'{"command": "approve", "args": ["D"], "operator": NaN}',
        b'{"command": "approve", "args": ["D"]}',
        b'"approve"',
        b"\xff\xfe",
    ],
)
def test_malformed_requests_are_refused(served, tmp_path: Path, line: bytes) -> None:
    op, path, digest = served
    before = len(events(tmp_path))
    (answer,) = send(path, line.replace(b'"D"', json.dumps(digest).encode()) + b"\n")
    assert answer["ok"] is False and answer["error"]
    unchanged(op, tmp_path, digest, before)


def test_a_stop_with_a_bad_name_still_stops(served, tmp_path: Path) -> None:
    _, path, _ = served
    before = len(events(tmp_path))
    (answer,) = send(path, request("stop", [], LONG) + b"\n")
    assert answer["ok"] is False and "stopped" in answer["error"] and "operator" in answer["error"]
    assert [e["event"] for e in events(tmp_path)[before:]] == ["stop"]


def test_good_requests_still_work_on_one_connection(served) -> None:
    op, path, digest = served
    lines = request("pending", []) + b"\n" + request("approve", [digest]) + b"\n"
    pending, approved = send(path, lines)
    assert pending["ok"] and digest in pending["text"]
    assert approved["ok"] and op.plans.get(digest).status == "approved"


@pytest.mark.parametrize(
    "line",
    [
        b'{"command": "stop", "args": ["now"], "operator": "alice"}',
        b'{"command": "stop", "operator": "alice", "force": true}',
        b'{"command": "stop", "args": "now", "operator": "alice"}',
        b'{"command": "stop", "args": {"a": 1}, "operator": "alice"}',
        b'{"command": "stop", "args": [], "operator": 5}',
        b'{"command": "stop"}',
        b'{"command": "stop", "operator": "alice", "operator": "bob"}',
        b'{"command": "stop", "args": [NaN], "operator": "alice"}',
        b'{"command": "stop", "args": [[[[[[[[[[[]]]]]]]]]]], "operator": "alice"}',
    ],
)
def test_a_malformed_stop_stops_then_says_what_was_wrong(served, tmp_path: Path, line: bytes):
    op, path, digest = served
    robot = op.call(lambda: op.backend._forwarded())
    before, stops = len(events(tmp_path)), robot.stops
    (answer,) = send(path, line + b"\n")
    assert robot.stops == stops + 1  # the arm was stopped
    assert [e["event"] for e in events(tmp_path)[before:]] == ["stop"]
    assert answer["ok"] is False and answer["error"].startswith("The arm was stopped")
    assert op.plans.get(digest).status == "awaiting_approval"


def test_a_good_stop_stops_and_says_so(served, tmp_path: Path) -> None:
    _, path, _ = served
    (answer,) = send(path, request("stop", []) + b"\n")
    assert answer == {"ok": True, "text": "Stopped."}
    assert [e for e in events(tmp_path) if e["event"] == "stop"][-1]["data"]["who"] == (
        "operator alice"
    )
