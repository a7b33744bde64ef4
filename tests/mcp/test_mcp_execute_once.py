"""execute_plan over MCP uses the operator's approval once: two calls for one digest at once end
with one execution and an ApprovalError tool error for the other."""

from __future__ import annotations

import asyncio
import json
import sys
import threading
from pathlib import Path
from typing import Any

import pytest
from mcp.server.mcpserver.exceptions import ToolError
from operator_stub import approver
from operator_stub import robot as still_robot

from hammr.audit import AuditLog
from hammr.errors import ApprovalError
from hammr.mcp.observations import ObservationStore
from hammr.mcp.server import build_server
from hammr.mcp.wire import error_from_text
from hammr.operator import Operator

WAIT = 60.0
"""Seconds the test waits at most for an event (generous: the machine is shared)."""


@pytest.mark.parametrize("decided_by", ["operator", "callback"])
def test_two_execute_plan_calls_at_once_run_one_execution(tmp_path: Path, decided_by: str) -> None:
    robot = still_robot()
    looking = threading.Event()
    release = threading.Event()
    refuse = robot.get_camera_observation

    def held_look(camera: str) -> Any:  # the execution is still running when the other call comes
        looking.set()
        release.wait(WAIT)
        return refuse(camera)

    robot.get_camera_observation = held_look
    callback = approver() if decided_by == "callback" else None
    operator = Operator(robot, audit=AuditLog(tmp_path / "audit.jsonl"), approver=callback)
    server = build_server(operator, ObservationStore(tmp_path / "observations"))
    digest = operator.propose("mcp client", "reach the red target").plan.digest
    if decided_by == "operator":
        operator.approve(digest, "alice")

    async def execute() -> tuple[str, Any]:
        try:
            return "ok", await server.call_tool("execute_plan", {"digest": digest})
        except ToolError as exc:
            return "refused", str(exc)

    async def both() -> list[tuple[str, Any]]:
        first = asyncio.ensure_future(execute())
        second = asyncio.ensure_future(execute())
        await asyncio.wait({first, second}, return_when=asyncio.FIRST_COMPLETED)
        release.set()  # one call has ended: let the execution end too
        return [await first, await second]

    switching = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # the worker threads take turns as often as they can
    try:
        outcomes = asyncio.run(asyncio.wait_for(both(), WAIT))
    finally:
        sys.setswitchinterval(switching)
        release.set()
        operator.close()
    assert sorted(kind for kind, _ in outcomes) == ["ok", "refused"], outcomes
    refusal = next(value for kind, value in outcomes if kind == "refused")
    assert "[ApprovalError]" in refusal and "executing now" in refusal, refusal
    assert isinstance(error_from_text(refusal), ApprovalError)  # what McpBackend raises
    assert operator.plans.get(digest).status == "awaiting_approval"  # the approval was used
    lines = (tmp_path / "audit.jsonl").read_text().splitlines()
    assert sum(json.loads(line)["event"] == "execute" for line in lines) == 1
