"""Bad input at the console's HTTP API: 4xx with a sentence, never "the robot backend failed",
and nothing changes (no audit record, no plan, no scene)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import pytest
from starlette.testclient import TestClient

from hammr.console import AccessGuard, Console
from hammr.console.app import build_app

BASE = "http://127.0.0.1:8765"
JSON_POST = {"Origin": BASE, "Content-Type": "application/json"}
LONG = "a" * 10_000


@pytest.fixture(scope="module")
def client(console: Console) -> Iterator[TestClient]:
    guard = AccessGuard("127.0.0.1", 8765)
    with TestClient(build_app(console, guard), base_url=BASE) as made:
        made.headers["X-Hammr-Token"] = guard.token
        yield made


@pytest.fixture
def digest(client: TestClient) -> str:
    """The digest of the newest plan the console shows."""
    answer = client.post("/api/plan", json={"command": "pick up the red cube"}, headers=JSON_POST)
    assert answer.status_code == 200, answer.text
    return str(answer.json()["digest"])


def raw(client: TestClient, path: str, content: bytes) -> Any:
    return client.post(path, content=content, headers=JSON_POST)


def refused(answer: Any, *statuses: int) -> str:
    """The error sentence of a refused request (asserting its status and that it blames no
    backend)."""
    assert answer.status_code in (statuses or (400,)), (answer.status_code, answer.text)
    error = answer.json()["error"]
    assert isinstance(error, str) and error
    assert "backend" not in error.lower() and "Error:" not in error, error
    assert len(error) < 1_000, "the refusal must not echo the whole input"
    return error


def deep(depth: int) -> str:
    return "[" * depth + "]" * depth


def unchanged(console: Console, before: int, path: str) -> None:
    """Nothing was recorded since ``before`` records, but for a stop: a stop request always
    stops the arm, however it is malformed."""
    after = [json.loads(line)["event"] for line in console.audit.path.read_text().splitlines()]
    assert after[before:] == (["stop"] * (len(after) - before) if path == "/api/stop" else [])


ENDPOINTS = {
    "/api/plan": {"command": "pick up the red cube"},
    "/api/edit": {"digest": "0" * 64, "text": "raise the lift height by 2 cm"},
    "/api/ground": {"digest": "0" * 64},
    "/api/approve": {"digest": "0" * 64, "approver": "alice", "grounded_digest": None},
    "/api/reject": {"digest": "0" * 64, "reason": "not now", "approver": "alice"},
    "/api/stop": {"approver": "alice"},
    "/api/scene": {"seed": 3},
}


@pytest.mark.parametrize("path", sorted(ENDPOINTS))
@pytest.mark.parametrize("depth", [40, 1000, 100_000])
def test_a_deeply_nested_body_is_bad_input(
    client: TestClient, console: Console, path: str, depth: int
) -> None:
    before = len(console.audit)
    field = next(iter(ENDPOINTS[path]))
    body = f'{{"{field}": {deep(depth)}}}'.encode()
    refused(raw(client, path, body), 400, 413)
    refused(raw(client, path, deep(depth).encode()), 400, 413)
    unchanged(console, before, path)


@pytest.mark.parametrize("path", sorted(ENDPOINTS))
def test_a_body_over_the_size_limit_is_413(client: TestClient, console: Console, path: str) -> None:
    before = len(console.audit)
    field = next(iter(ENDPOINTS[path]))
    body = json.dumps({field: "x" * 100_000}).encode()
    assert "large" in refused(raw(client, path, body), 413)
    unchanged(console, before, path)


@pytest.mark.parametrize(
    ("path", "field"),
    [(path, field) for path, body in sorted(ENDPOINTS.items()) for field in body],
)
@pytest.mark.parametrize("value", [5, 2.5, True, [], ["alice"], {}, {"a": "b"}, LONG, "\x00x"])
def test_a_wrong_or_oversized_field_is_bad_input(
    client: TestClient, console: Console, digest: str, path: str, field: str, value: object
) -> None:
    body = {**ENDPOINTS[path], field: value}
    if "digest" in body and field != "digest":
        body["digest"] = digest
    if path == "/api/scene" and isinstance(value, int) and not isinstance(value, bool):
        return  # a whole number is a seed
    before = len(console.audit)
    answer = client.post(path, json=body, headers=JSON_POST)
    error = refused(answer)
    assert field in error, error
    unchanged(console, before, path)
    assert console.status()["current"] == digest


def test_a_stop_with_a_bad_name_still_stops_and_says_so(
    client: TestClient, console: Console
) -> None:
    for name in (LONG, 5, ["bob"], "bob\nalice"):
        before = len(console.audit)
        answer = client.post("/api/stop", json={"approver": name}, headers=JSON_POST)
        error = refused(answer)
        assert "approver" in error and "stopped" in error
        stops = [json.loads(line) for line in console.audit.path.read_text().splitlines()]
        last = stops[before:]
        assert [r["event"] for r in last] == ["stop"]
        assert last[0]["data"]["who"] == console.operator_name


@pytest.mark.parametrize(
    ("kind", "body"),
    [
        ("text/plain", b'{"approver": "alice"}'),
        ("application/x-www-form-urlencoded", b"approver=alice"),
        ("multipart/form-data; boundary=x", b"--x--"),
        (None, b""),
        (None, b'{"approver": "alice"}'),
        ("application/json", b"not json"),
    ],
)
def test_a_stop_in_any_body_stops_and_says_what_was_wrong(
    client: TestClient, console: Console, kind: str | None, body: bytes
) -> None:
    headers = {"Origin": BASE} if kind is None else {"Origin": BASE, "Content-Type": kind}
    before = len(console.audit)
    error = refused(client.post("/api/stop", content=body, headers=headers))
    assert "stopped" in error
    events = [json.loads(line) for line in console.audit.path.read_text().splitlines()]
    assert [r["event"] for r in events[before:]] == ["stop"]


def test_a_state_change_not_sent_as_json_is_refused_unrun(
    client: TestClient, console: Console
) -> None:
    before = len(console.audit)
    for path, body in sorted(ENDPOINTS.items()):
        if path == "/api/stop":
            continue
        answer = client.post(
            path,
            content=json.dumps(body).encode(),
            headers={"Origin": BASE, "Content-Type": "text/plain"},
        )
        assert "Send JSON" in refused(answer)
    unchanged(console, before, "/api/plan")


@pytest.mark.parametrize("method", ["PUT", "PATCH", "DELETE"])
def test_a_stop_by_any_state_changing_method_stops(
    client: TestClient, console: Console, method: str
) -> None:
    before = len(console.audit)
    answer = client.request(method, "/api/stop", content=b"{}", headers=JSON_POST)
    assert answer.status_code == 200, answer.text
    events = [json.loads(line) for line in console.audit.path.read_text().splitlines()]
    assert [r["event"] for r in events[before:]] == ["stop"]
    refused_elsewhere = client.request(method, "/api/approve", content=b"{}", headers=JSON_POST)
    assert refused_elsewhere.status_code == 405


def test_a_stop_from_another_origin_is_still_refused(client: TestClient, console: Console) -> None:
    before = len(console.audit)
    for origin in ("http://evil.example", None):
        headers = {"Content-Type": "text/plain"} if origin is None else {"Origin": origin}
        answer = client.post("/api/stop", content=b"{}", headers=headers)
        assert answer.status_code == 403
    unchanged(console, before, "/api/plan")


@pytest.mark.parametrize("seed", [-1, 2**64, 10**30])
def test_a_seed_out_of_range_is_bad_input(client: TestClient, console: Console, seed: int) -> None:
    client.post("/api/plan", json={"command": "pick up the red cube"}, headers=JSON_POST)
    before = len(console.audit)
    assert "seed" in refused(client.post("/api/scene", json={"seed": seed}, headers=JSON_POST))
    assert len(console.audit) == before


@pytest.mark.parametrize(
    "body",
    [
        b'{"command": "pick up the red cube", "command": "pick up the blue cube"}',
        b'{"command": "pick up the red cube", "approver": "mallory"}',
        b'{"command": NaN}',
        b'{"command": "pick up the red cube", "x": 1e999}',
        b'{"command": "\\ud800 pick up the red cube"}',
        b"\xff\xfe{}",
        b'"pick up the red cube"',
        b"",
    ],
)
def test_a_malformed_plan_request_is_bad_input(
    client: TestClient, console: Console, body: bytes
) -> None:
    before = len(console.audit)
    refused(raw(client, "/api/plan", body))
    assert len(console.audit) == before


def test_a_digest_that_is_no_digest_is_refused_without_being_echoed(
    client: TestClient, console: Console
) -> None:
    for path in ("/api/edit", "/api/ground", "/api/approve", "/api/reject"):
        body = {**ENDPOINTS[path], "digest": "z" * 5_000}
        error = refused(client.post(path, json=body, headers=JSON_POST))
        assert "digest" in error and "zzzz" not in error


def test_good_input_still_works(client: TestClient, console: Console, digest: str) -> None:
    edited = client.post(
        "/api/edit",
        json={"digest": digest, "text": "raise the lift height by 2 cm"},
        headers=JSON_POST,
    )
    assert edited.status_code == 200, edited.text
    stop = client.post("/api/stop", json={}, headers=JSON_POST)
    assert stop.status_code == 200 and stop.json()["status"] in ("idle", "finished")
    scene = client.post("/api/scene", json={"seed": None}, headers=JSON_POST)
    assert scene.status_code == 200, scene.text
