"""McpBackend: hammr's own agents drive a robot served over MCP (stdio), both ways: raw (the
operator's manual session, hammr's gate on this side) and gated (the operator's callback at
the server approves; the server's agents execute)."""

from __future__ import annotations

import math
import sys

import pytest
from conftest import MANUAL, server_env

from hammr.approval import always_approve
from hammr.backend import PROTOCOL_VERSION
from hammr.errors import ApprovalError, InvalidInputError
from hammr.mcp import McpBackend
from hammr.pipeline import run
from hammr.testing import check_backend

COMMAND = "pick up the red block and lift it up to the target"


@pytest.fixture
def served(audit_file):
    args = ["-m", "hammr.mcp", "--audit", str(audit_file), MANUAL, "--speed-cap", "1.0"]
    args += ["--scoring", "--approver", "operator_stub:approver"]
    with McpBackend.stdio(sys.executable, args, env=server_env()) as backend:
        yield backend


def test_pick_and_lift_episodes_through_mcp(served):
    assert served.protocol_version == PROTOCOL_VERSION
    report = check_backend(served, task="pick_and_lift")  # the protocol holds across MCP
    assert report.ok, str(report)
    scorer = served.scorer()

    # Raw: hammr's gate here, every move and grip a tool call inside the manual session.
    result = run(COMMAND, approve=always_approve, backend=served, scorer=scorer, seed=0)
    assert result.task is not None and result.task.parameters == {"color": "red"}
    assert result.executed and result.solved, result.error
    assert len(result.execution.outcomes) == len(result.plan.steps)

    with pytest.raises(ApprovalError, match="outside the operator's manual-session bounds"):
        served.move_to_position([0.9, 0.0, 0.3])
    with pytest.raises(InvalidInputError):
        served.control_gripper("grab")
    for bad in ({"yaw": math.nan}, {"approach": (0.0, 0.0)}, {"speed": math.inf}):
        with pytest.raises(InvalidInputError):  # refused here, before anything is sent
            served.move_to_position([0.4, 0.0, 0.3], **bad)
    with pytest.raises(InvalidInputError):
        served.reachable([0.4, 0.0, math.inf])

    # Gated: the server plans, its operator approves, its agents execute.
    served.load_task("pick_and_lift", seed=1, variation=0)
    plan = served.propose_plan(COMMAND)
    episode = served.execute_plan(plan["digest"])
    assert episode["approver"] == "test operator"
    assert episode["executed"] and episode["solved"], episode["error"]
    with pytest.raises(ApprovalError, match="used once"):
        served.execute_plan(plan["digest"])
