"""Bad tool arguments at the MCP server: a tool error naming hammr's input error, with the
call in the audit log, the server alive, nothing coerced or dropped and nothing reaching the
robot."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import operator_stub
import pytest
from mcp import Client

from hammr.audit import AuditLog, verify
from hammr.mcp.observations import ObservationStore
from hammr.mcp.server import build_server
from hammr.operator import Operator

LONG = "a" * 10_000


def nested(depth: int) -> list[Any]:
    value: list[Any] = []
    for _ in range(depth - 1):
        value = [value]
    return value


BAD_TEXT = [nested(40), nested(9), LONG, 5, 2.5, True, None, [], {}, ["a"], "\x00x", "a\u202eb"]

CALLS = {
    "propose_plan": {"command": "reach the red target"},
    "edit_plan": {"digest": "0" * 64, "text": "raise the lift height by 2 cm"},
    "plan_status": {"digest": "0" * 64},
    "preview_plan": {"digest": "0" * 64},
    "execute_plan": {"digest": "0" * 64},
    "load_task": {"task_name": "reach_target"},
    "task_variations": {"task_name": "reach_target"},
    "get_camera_observation": {"camera": "front"},
    "detect_object_3d": {"text_prompt": "red cube"},
}


@pytest.fixture
def served(tmp_path: Path) -> Iterator[tuple[Operator, Any]]:
    operator = Operator(operator_stub.robot(), audit=AuditLog(tmp_path / "audit.jsonl"))
    yield operator, build_server(operator, ObservationStore(tmp_path / "observations"))
    operator.close()


def calls(server: Any, *requests: tuple[str, dict[str, Any]]) -> list[tuple[bool, str]]:
    """Each tool call's (is_error, text), through the SDK's own client, in-process."""

    async def go() -> list[tuple[bool, str]]:
        out = []
        async with Client(server) as client:
            for name, arguments in requests:
                result = await client.call_tool(name, arguments)
                text = " ".join(getattr(c, "text", "") for c in result.content)
                out.append((bool(result.is_error), text))
        return out

    return asyncio.run(go())


def records(operator: Operator) -> list[dict[str, Any]]:
    return [json.loads(line) for line in operator.audit.path.read_text().splitlines()]


def bad_calls() -> list[tuple[str, str, object]]:
    return [
        (tool, field, value)
        for tool, arguments in sorted(CALLS.items())
        for field in arguments
        for value in BAD_TEXT
    ]


def test_every_bad_text_argument_is_an_audited_input_error(served) -> None:
    operator, server = served
    requests = [(tool, {**CALLS[tool], field: value}) for tool, field, value in bad_calls()]
    answers = calls(server, *requests)
    for (tool, field, value), (is_error, text) in zip(bad_calls(), answers, strict=True):
        where = (tool, field, repr(value)[:40], text[:200])
        assert is_error, where
        assert "[InvalidInputError]" in text and field in text, where
        assert "Recursion" not in text and "stands still" not in text, where
        assert len(text) < 2_000, where
    audited = [r["data"] for r in records(operator) if r["event"] == "mcp.call"]
    assert len(audited) == len(requests)
    assert not any(r["ok"] for r in audited)
    assert all(len(r["arguments"]) <= 2_000 for r in audited)
    assert not [r for r in records(operator) if r["event"] in ("plan", "task_loaded")]
    assert verify(operator.audit.path).ok
    ((alive, _),) = calls(server, ("get_current_state", {}))
    assert not alive


@pytest.mark.parametrize(
    ("tool", "arguments", "field"),
    [
        ("propose_plan", {"command": "reach the red target", "approver": "me"}, "approver"),
        ("propose_plan", {"command": "reach the red target", "ctx": {}}, "ctx"),
        ("stop", {"who": "me"}, "who"),
        ("load_task", {"task_name": "reach_target", "seed": 10**30}, "seed"),
        ("load_task", {"task_name": "reach_target", "seed": -1}, "seed"),
        ("load_task", {"task_name": "reach_target", "seed": True}, "seed"),
        ("load_task", {"task_name": "reach_target", "seed": "3"}, "seed"),
        ("load_task", {"task_name": "reach_target", "variation": 2**40}, "variation"),
        ("get_camera_observation", {"camera": "front", "include_image": "yes"}, "include_image"),
        ("get_camera_observation", {"camera": "front", "include_image": 1}, "include_image"),
        ("propose_plan", {"command": "reach the red target " * 20}, "command"),
        ("edit_plan", {"digest": "A" * 64, "text": "faster"}, "digest"),
        ("control_gripper", {"action": ["open"]}, "action"),
        ("move_to_position", {"x": 0.5, "y": 0.0, "z": nested(40)}, "z"),
        ("move_to_position", {"x": 0.5, "y": 0.0, "z": 0.2, "speed": 1e-300}, "speed"),
        ("move_to_position", {"x": 0.5, "y": 0.0, "z": 0.2, "speed": 0.0009}, "speed"),
        ("move_to_position", {"x": 0.5, "y": 0.0, "z": 0.2, "yaw": 1e300}, "yaw"),
        ("move_to_position", {"x": 0.5, "y": 0.0, "z": 0.2, "yaw": -4.0}, "yaw"),
        ("check_reachable", {"x": 0.5, "y": 0.0, "z": 0.2, "yaw": 1e300}, "yaw"),
        ("check_reachable", {"x": 0.5, "y": 0.0, "z": 0.2, "yaw": 3.2}, "yaw"),
    ],
)
def test_unknown_out_of_range_or_coercible_arguments_are_refused(
    served, tool: str, arguments: dict[str, Any], field: str
) -> None:
    operator, server = served
    ((is_error, text),) = calls(server, (tool, arguments))
    assert is_error and "[InvalidInputError]" in text and field in text, text[:300]
    assert "stands still" not in text and "Recursion" not in text, text[:300]
    assert not [r for r in records(operator) if r["event"] in ("plan", "task_loaded")]
    stops = [r for r in records(operator) if r["event"] == "stop"]
    assert len(stops) == (1 if tool == "stop" else 0)  # a stop is never refused: it stops
    (audited,) = [r["data"] for r in records(operator) if r["event"] == "mcp.call"]
    assert audited["tool"] == tool and audited["ok"] is False


def test_arguments_too_deep_for_a_client_to_send_are_refused_and_audited(served) -> None:
    """The SDK's client cannot send 1000 levels (its JSON parser refuses them on the wire);
    the server's own entry point refuses them too, as input, and records the call."""
    from mcp.server.mcpserver.exceptions import ToolError

    operator, server = served

    async def go(arguments: dict[str, Any]) -> str:
        with pytest.raises(ToolError) as refused:
            await server.call_tool("propose_plan", arguments)
        return str(refused.value)

    for arguments in (
        {"command": nested(1000)},
        {"command": "reach the red target", "extra": nested(1000)},
        {"command": "reach the red target", nested_key(): 1},
    ):
        text = asyncio.run(go(arguments))
        assert "[InvalidInputError]" in text and "Recursion" not in text, text[:300]
    audited = [r["data"] for r in records(operator) if r["event"] == "mcp.call"]
    assert len(audited) == 3 and not any(r["ok"] for r in audited)
    assert not [r for r in records(operator) if r["event"] == "plan"]


def nested_key() -> str:
    return "k" * 10_000


def test_good_arguments_still_work(served) -> None:
    _, server = served
    (plan, loaded, stopped) = calls(
        server,
        ("propose_plan", {"command": "reach the red target"}),
        ("load_task", {"task_name": "reach_target", "seed": 2**63 - 1, "variation": 0}),
        ("stop", {}),
    )
    assert not plan[0] and '"digest"' in plan[1]
    assert loaded[0] and "stands still" in loaded[1]  # it reached the (still) robot
    assert not stopped[0]
