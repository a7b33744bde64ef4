"""The console's HTTP rules, through Starlette's TestClient: token, Host, Origin, digests."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from typing import Any

import pytest
from starlette.testclient import TestClient

from hammr.console import AccessGuard, Console
from hammr.console.app import build_app

BASE = "http://127.0.0.1:8765"
ORIGIN = {"Origin": BASE}


@pytest.fixture(scope="module")
def guard() -> AccessGuard:
    return AccessGuard("127.0.0.1", 8765)


@pytest.fixture(scope="module")
def client(console: Console, guard: AccessGuard) -> Iterator[TestClient]:
    with TestClient(build_app(console, guard), base_url=BASE) as made:
        made.headers["X-Hammr-Token"] = guard.token
        yield made


def post(client: TestClient, path: str, body: object, **headers: str) -> Any:
    return client.post(path, json=body, headers={**ORIGIN, **headers})


def events(console: Console) -> list[dict[str, Any]]:
    with console.audit.path.open() as f:
        return [json.loads(line) for line in f]


def test_the_page_needs_the_token(console: Console, guard: AccessGuard) -> None:
    with TestClient(build_app(console, guard), base_url=BASE) as bare:
        assert bare.get("/").status_code == 403
        assert bare.get("/?token=wrong").status_code == 403
        assert bare.get("/api/status").status_code == 403
        assert bare.get("/api/stream").status_code == 403
        assert bare.get("/api/frame.jpg").status_code == 403
        page = bare.get(f"/?token={guard.token}")
        assert page.status_code == 200 and "hammr console" in page.text
        assert bare.get(f"/api/frame.jpg?token={guard.token}").content[:2] == b"\xff\xd8"


def test_a_post_without_the_token_changes_nothing(console: Console, guard: AccessGuard) -> None:
    before = len(console.audit)
    with TestClient(build_app(console, guard), base_url=BASE) as bare:
        answer = bare.post("/api/plan", json={"command": "pick up the red cube"}, headers=ORIGIN)
    assert answer.status_code == 403
    assert len(console.audit) == before


def test_another_host_name_is_refused(console: Console, guard: AccessGuard) -> None:
    with TestClient(build_app(console, guard), base_url="http://evil.example:8765") as other:
        assert other.get(f"/?token={guard.token}").status_code == 403


def test_state_changes_need_the_consoles_origin(client: TestClient, console: Console) -> None:
    before = len(console.audit)
    command = {"command": "pick up the red cube"}
    assert client.post("/api/plan", json=command).status_code == 403
    assert post(client, "/api/plan", command, Origin="http://evil.example").status_code == 403
    assert client.get("/api/plan").status_code == 405
    assert client.put("/api/plan", json=command, headers=ORIGIN).status_code == 405
    form = client.post("/api/plan", data={"command": "x"}, headers=ORIGIN)
    assert form.status_code == 400
    assert len(console.audit) == before
    assert post(client, "/api/plan", command).status_code == 200


def test_an_approval_names_the_newest_plan_shown(client: TestClient, console: Console) -> None:
    first = post(client, "/api/plan", {"command": "pick up the red cube"}).json()
    edited = post(
        client, "/api/edit", {"digest": first["digest"], "text": "increase grasp offset to 2 cm"}
    ).json()
    assert edited["version"] == 2 and edited["digest"] != first["digest"]
    stale = post(client, "/api/approve", {"digest": first["digest"], "approver": "alice"})
    assert stale.status_code == 409 and "newest plan" in stale.json()["error"]
    unknown = post(client, "/api/approve", {"digest": "0" * 64, "approver": "alice"})
    assert unknown.status_code == 400
    nameless = post(client, "/api/approve", {"digest": edited["digest"]})
    assert nameless.status_code == 400
    grounded = post(client, "/api/ground", {"digest": edited["digest"]}).json()
    assert grounded["plan_digest"] == edited["digest"] and grounded["objects"]
    assert grounded["image"].startswith("data:image/png;base64,")
    other_view = post(
        client,
        "/api/approve",
        {"digest": edited["digest"], "approver": "alice", "grounded_digest": "f" * 64},
    )
    assert other_view.status_code == 409
    assert console.episode()["status"] != "running"
    decided = [e for e in events(console) if e["event"] == "decision"]
    assert all(e["data"]["digest"] != first["digest"] for e in decided)


def test_a_rejection_is_recorded_with_its_reason_and_nothing_moves(
    client: TestClient, console: Console
) -> None:
    plan = post(client, "/api/plan", {"command": "pick up the red cube"}).json()
    post(client, "/api/ground", {"digest": plan["digest"]})
    tool = console.operator.state().tool_position
    rejected = post(
        client,
        "/api/reject",
        {"digest": plan["digest"], "reason": "too close to the edge", "approver": "bob"},
    ).json()
    assert rejected["status"] == "rejected" and rejected["approver"] == "bob"
    again = post(client, "/api/approve", {"digest": plan["digest"], "approver": "bob"})
    assert again.status_code == 400
    assert list(console.operator.state().tool_position) == list(tool)
    decision = [e for e in events(console) if e["event"] == "decision"][-1]["data"]
    assert decision == {**decision, "kind": "reject", "approver": "bob"}
    assert decision["reason"] == "too close to the edge"
    assert not [e for e in events(console) if e["event"] == "execute"]
    trail = client.get("/api/audit").json()
    assert trail["verified"] is True and trail["session"][-1]["event"] == "decision"
    status = client.get("/api/status").json()
    assert status["holder"] == "console" and status["episode"]["status"] == "idle"


def test_two_approvals_sent_at_once_run_the_plan_once(client: TestClient, console: Console) -> None:
    assert console.wait(300)
    plan = post(client, "/api/plan", {"command": "reach the red target"}).json()
    approval = {"digest": plan["digest"], "approver": "alice"}
    started = sum(e["event"] == "execute" for e in events(console))
    barrier = threading.Barrier(2)
    answers: list[Any] = [None, None]

    def send(i: int) -> None:
        barrier.wait(60)
        answers[i] = post(client, "/api/approve", approval)

    senders = [threading.Thread(target=send, args=(i,)) for i in range(2)]
    for sender in senders:
        sender.start()
    for sender in senders:
        sender.join(300)
    assert sorted(a.status_code for a in answers) == [200, 409], [a.json() for a in answers]
    refused = next(a for a in answers if a.status_code == 409).json()["error"]
    assert "already approved" in refused or "executing" in refused or "executed" in refused
    assert console.wait(300)
    assert sum(e["event"] == "execute" for e in events(console)) == started + 1
    assert console.episode()["result"]["executed"], console.episode()
    again = post(client, "/api/approve", approval)  # the approval was used
    assert again.status_code == 409 and "already executed" in again.json()["error"]
    assert sum(e["event"] == "execute" for e in events(console)) == started + 1
