"""Over MCP a stop sticks to the plan it was given for: the operator stops plan A while the
server's agents are still looking, and a client's execute_plan of plan B (approved too) does not
let A move on."""

from __future__ import annotations

import asyncio
import json
import threading
from pathlib import Path
from typing import Any

from mcp import Client

from hammr.audit import AuditLog
from hammr.mcp.observations import ObservationStore
from hammr.mcp.server import build_server
from hammr.operator import Operator
from hammr.sim import MujocoBackend

WAIT = 120.0
"""Seconds the test waits at most for an event (generous: the machine is shared)."""


class HeldSim(MujocoBackend):
    """The server's simulator: holds capture number ``hold_at`` until ``go`` is set."""

    def __init__(self) -> None:
        super().__init__(width=160, height=120)
        self.captures = 0
        self.hold_at: int | None = None
        self.in_look = threading.Event()
        self.go = threading.Event()
        self.moves = 0

    def get_camera_observation(self, camera: str) -> Any:
        self.captures += 1
        if self.captures == self.hold_at:
            self.in_look.set()
            self.go.wait(WAIT)
        return super().get_camera_observation(camera)

    def move_to_position(self, *args: Any, **kwargs: Any) -> Any:
        self.moves += 1
        return super().move_to_position(*args, **kwargs)


def _text(result: Any) -> str:
    return " ".join(getattr(c, "text", "") for c in result.content)


def test_another_execute_plan_does_not_undo_the_operators_stop(tmp_path: Path) -> None:
    robot = HeldSim()
    op = Operator(robot, audit=AuditLog(tmp_path / "audit.jsonl"))
    server = build_server(op, ObservationStore(tmp_path / "obs"))

    async def go() -> tuple[dict[str, Any], int, dict[str, Any]]:
        async with Client(server) as client:
            await client.call_tool(
                "load_task", {"task_name": "reach_target", "seed": 0, "variation": 0}
            )
            digests = []
            for command in ("reach the red target", "touch the red target"):
                answer = await client.call_tool("propose_plan", {"command": command})
                digests.append(json.loads(_text(answer))["digest"])
            a, b = digests
            op.approve(a, "alice")
            op.approve(b, "alice")
            # the Motion agent's own look of A, after the run's sensing captured every camera
            robot.hold_at = robot.captures + len(robot.cameras()) + 1
            running = asyncio.create_task(client.call_tool("execute_plan", {"digest": a}))
            assert await asyncio.to_thread(robot.in_look.wait, WAIT)
            op.stop("alice")  # the operator stops A before it moved
            queued = asyncio.create_task(client.call_tool("execute_plan", {"digest": b}))
            while op.plans.get(b).status != "executing":  # B's claim was taken
                await asyncio.sleep(0.01)
            robot.go.set()
            result_a = json.loads(_text(await running))
            moves_a = robot.moves
            result_b = json.loads(_text(await queued))
            return result_a, moves_a, result_b

    try:
        result_a, moves_a, result_b = asyncio.run(go())
    finally:
        robot.go.set()
        op.close()
    assert moves_a == 0 and result_a["executed"] is False
    assert "stopped" in result_a["error"] or "Interrupted" in result_a["error"]
    assert "stopped" not in json.dumps(result_b)  # asked for after the stop: not stopped
