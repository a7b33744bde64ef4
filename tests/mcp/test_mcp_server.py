"""The MCP server over stdio, through the SDK's own client: the tools are listed with their
schemas, nothing moves without the operator, bad arguments are tool errors, the server lives."""

from __future__ import annotations

import asyncio
import base64
import json
import sys

from conftest import server_env
from mcp.client.session import ClientSession
from mcp.client.stdio import StdioServerParameters, stdio_client

from hammr.audit import verify

REFERENCE_TOOLS = {
    "load_task",
    "get_camera_observation",
    "detect_object_3d",
    "move_to_position",
    "control_gripper",
    "get_current_state",
    "stop",
    "propose_plan",
    "edit_plan",
    "execute_plan",
    "preview_plan",
}


def test_gated_server_refuses_motion_and_survives_bad_arguments(audit_file):
    async def session_run():
        params = StdioServerParameters(
            command=sys.executable,
            args=["-m", "hammr.mcp", "--audit", str(audit_file)],
            env=server_env(),
        )
        async with stdio_client(params) as (read, write), ClientSession(read, write) as s:
            await s.initialize()
            tools = {t.name: t for t in (await s.list_tools()).tools}
            assert set(tools) >= REFERENCE_TOOLS
            assert "task_success" not in tools  # ground truth only with --scoring
            move = tools["move_to_position"].input_schema
            assert set(move["required"]) == {"x", "y", "z"}
            assert tools["control_gripper"].input_schema["properties"]["action"]["enum"] == [
                "open",
                "close",
            ]

            async def call(name, **args):
                return await s.call_tool(name, args)

            def text(result):
                return " ".join(getattr(c, "text", "") for c in result.content)

            loaded = await call("load_task", task_name="pick_and_lift", seed=0, variation=0)
            assert not loaded.is_error and loaded.structured_content["parameters"] == {
                "color": "red"
            }
            before = (await call("get_current_state")).structured_content["tool_position"]

            refused = await call("move_to_position", x=0.5, y=0.0, z=0.2)
            assert refused.is_error and "[ApprovalError]" in text(refused)
            assert (await call("control_gripper", action="close")).is_error
            plan = await call("propose_plan", command="pick up the red block and lift it")
            digest = plan.structured_content["digest"]
            assert plan.structured_content["risk"] in ("low", "medium", "high")
            preview = await call("preview_plan", digest=digest)
            assert [c.type for c in preview.content] == ["image", "text"]
            steps = preview.structured_content["steps"]
            assert len(steps) == len(plan.structured_content["steps"])
            waiting = await call("execute_plan", digest=digest)
            assert waiting.is_error and "awaiting the operator's approval" in text(waiting)

            for name, args, words in (
                ("move_to_position", {"x": "far", "y": 0.0, "z": 0.2}, "x: Input should be"),
                ("move_to_position", {"x": 0.5, "y": 0.0}, "z: Field required"),
                ("control_gripper", {"action": "grab"}, "[InvalidInputError]"),
                ("execute_plan", {"digest": "not-a-digest"}, "digest"),
                ("load_task", {"task_name": "juggle"}, "InvalidInputError"),
                ("get_camera_observation", {"camera": "rear"}, "Unknown camera"),
                ("edit_plan", {"digest": "0" * 64, "text": "faster"}, "No plan"),
            ):
                bad = await s.call_tool(name, args)
                assert bad.is_error and words in text(bad), (name, text(bad))

            state = await call("get_current_state")  # the server lives; nothing moved
            assert not state.is_error and state.structured_content["tool_position"] == before
            assert state.structured_content["gated"] is True

            obs = await call("get_camera_observation", camera="front")
            assert [c.type for c in obs.content] == ["image", "text"]
            assert base64.b64decode(obs.content[0].data)[:4] == b"\x89PNG"
            arrays = await s.read_resource(obs.structured_content["arrays_uri"])
            assert len(base64.b64decode(arrays.contents[0].blob)) > 640 * 480
            assert (await call("stop")).structured_content == {"stopped": True}

    asyncio.run(session_run())
    assert verify(audit_file).ok
    records = [json.loads(line) for line in audit_file.read_text().splitlines()]
    calls = [r["data"] for r in records if r["event"] == "mcp.call"]
    refused = [c for c in calls if c["tool"] == "move_to_position" and not c["ok"]]
    assert refused and "manual session" in refused[0]["error"]
    assert {c["tool"] for c in calls} >= {"load_task", "execute_plan", "stop", "get_current_state"}
    malformed = [c for c in calls if c["tool"] == "control_gripper" and "grab" in c["arguments"]]
    assert malformed and not malformed[0]["ok"]  # calls with invalid arguments are audited too
