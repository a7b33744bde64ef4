"""What a client meets first: the state before any task, a plan the loaded scene cannot run,
the approver of an execution that failed before sealing, the server's version."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import operator_stub
import pytest
from mcp import Client

import hammr
from hammr.audit import AuditLog
from hammr.mcp.observations import ObservationStore
from hammr.mcp.server import build_server
from hammr.operator import Operator
from hammr.sim.backend import MujocoBackend


def _served(backend: Any, tmp_path: Path) -> tuple[Operator, Any]:
    operator = Operator(backend, audit=AuditLog(tmp_path / "audit.jsonl"))
    return operator, build_server(operator, ObservationStore(tmp_path / "observations"))


@pytest.fixture
def sim(tmp_path: Path) -> Iterator[tuple[Operator, Any]]:
    operator, server = _served(MujocoBackend(width=160, height=120), tmp_path)
    yield operator, server
    operator.close()


def _calls(server: Any, *requests: tuple[str, dict[str, Any]]) -> list[Any]:
    async def go() -> list[Any]:
        async with Client(server) as client:
            return [await client.call_tool(name, args) for name, args in requests]

    return asyncio.run(go())


def _text(result: Any) -> str:
    return " ".join(getattr(c, "text", "") for c in result.content)


def test_the_state_before_any_task_says_who_controls_and_that_no_task_is_loaded(sim) -> None:
    _, server = sim
    before, loaded, after = _calls(
        server,
        ("get_current_state", {}),
        ("load_task", {"task_name": "reach_target", "seed": 1, "variation": 0}),
        ("get_current_state", {}),
    )
    assert not before.is_error, _text(before)
    state = before.structured_content
    assert state["task"] is None and state["gated"] is True and state["controller"] is None
    assert state["tool_position"] is None and "load_task" in state["note"]
    assert not loaded.is_error and not after.is_error
    now = after.structured_content
    assert now["task"] == {"name": "reach_target", "variation": 0, "seed": 1}
    assert len(now["tool_position"]) == 3 and now["controller"] == "mcp client (stdio)"


def test_a_plan_the_loaded_scene_cannot_run_is_refused_at_proposal(sim) -> None:
    operator, server = sim
    violet = 16  # pick_and_lift's variation with a violet block only
    loaded, red, right = _calls(
        server,
        ("load_task", {"task_name": "pick_and_lift", "seed": 0, "variation": violet}),
        ("propose_plan", {"command": "pick up the red block and lift it up to the target"}),
        ("propose_plan", {"command": "pick up the violet block and lift it up to the target"}),
    )
    assert loaded.structured_content["parameters"] == {"color": "violet"}
    assert red.is_error and "[InvalidInputError]" in _text(red)
    words = _text(red)
    assert "violet" in words and "variation=0" in words  # what is laid out, what would fit
    assert not right.is_error
    assert [r.plan.color for r in operator.plans.records()] == ["violet"]  # nothing recorded
    wrong_task = _calls(server, ("propose_plan", {"command": "reach the red target"}))[0]
    assert wrong_task.is_error and "reach_target" in _text(wrong_task)


def test_an_execution_the_operator_approved_reports_its_approver_even_when_it_fails(
    tmp_path: Path,
) -> None:
    operator, server = _served(operator_stub.robot(), tmp_path)  # its cameras refuse to look
    try:
        (proposed,) = _calls(server, ("propose_plan", {"command": "reach the red target"}))
        digest = proposed.structured_content["digest"]
        operator.approve(digest, "alice")
        (ran,) = _calls(server, ("execute_plan", {"digest": digest}))
        assert not ran.is_error and ran.structured_content["executed"] is False
        assert ran.structured_content["approver"] == "alice"
    finally:
        operator.close()


def test_the_server_says_its_version(tmp_path: Path) -> None:
    operator, server = _served(operator_stub.robot(), tmp_path)

    async def go() -> str:
        async with Client(server) as client:
            return str(client.server_info.version)

    try:
        assert asyncio.run(go()) == hammr.__version__
    finally:
        operator.close()
