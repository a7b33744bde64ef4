"""The operator core: only the operator's side approves; approvals are used once; manual
sessions bound raw moves; one controller at a time; stop; everything audited."""

from __future__ import annotations

import dataclasses
import json
import threading

import numpy as np
import pytest

from hammr.audit import AuditLog, verify
from hammr.backend import (
    PROTOCOL_VERSION,
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    Observation,
    Reachability,
    RobotState,
    TaskInfo,
)
from hammr.errors import ApprovalError
from hammr.grounded import GroundedPlan
from hammr.operator import Bounds, ControlError, Operator
from hammr.operator.channel import OperatorChannel, ask, main
from hammr.operator.grounding import differences


class ScriptedRobot:
    """A v2 backend with no physics; records the thread and the arguments of every motion."""

    protocol_version = PROTOCOL_VERSION
    gripper = GripperGeometry(0.08, 0.02, 0.01, 0.009, 0.1, 0.03, 0.06)
    capabilities = Capabilities(default_speed=0.3, max_speed=1.0)

    def __init__(self) -> None:
        self.motions: list[tuple[str, object]] = []
        self.threads: set[str] = set()
        self.position = np.array([0.4, 0.0, 0.3])
        self.stops = 0

    def task_variations(self, name):
        return ({},)

    def load_task(self, name, *, seed=None, variation=None):
        self.threads.add(threading.current_thread().name)
        return TaskInfo(name, 0, 1, {}, ("do it",), seed)

    def cameras(self):
        return ("front",)

    def get_camera_observation(self, camera):
        self.threads.add(threading.current_thread().name)
        z = np.zeros((4, 4), np.float32)
        return Observation(
            camera,
            np.zeros((4, 4, 3), np.uint8),
            z,
            np.zeros((4, 4, 3), np.float32),
            np.eye(3),
            np.eye(4),
        )

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):
        self.threads.add(threading.current_thread().name)
        self.motions.append(("move", speed))
        self.position = np.asarray(position, float)
        return MoveResult(True, self.position.copy(), 0.0, 1, 0.1)

    def reachable(self, position, *, yaw=None, approach=None):
        return Reachability(True)

    def control_gripper(self, action):
        self.motions.append(("gripper", action))
        return GripperResult(action, 0.08 if action == "open" else 0.0, False)

    def get_state(self):
        return RobotState(self.position.copy(), np.eye(3), 0.0, np.zeros(7), 0.08, False)

    def stop(self):
        self.stops += 1


@pytest.fixture
def robot():
    return ScriptedRobot()


def make(robot, tmp_path, **kwargs):
    return Operator(robot, audit=AuditLog(tmp_path / "audit.jsonl"), **kwargs)


def events(tmp_path):
    lines = (tmp_path / "audit.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


def test_unapproved_plan_is_refused_and_an_approval_is_used_once(robot, tmp_path):
    op = make(robot, tmp_path)
    record = op.propose("client", "reach the red target")
    with pytest.raises(ApprovalError, match="awaiting the operator's approval"):
        op.execute("client", record.plan.digest)
    assert robot.motions == []
    op.approve(record.plan.digest, "alice")
    result = op.execute("client", record.plan.digest)  # the scripted images hold no target
    assert result.error and not result.executed
    assert robot.threads == {"hammr-robot_0"}
    op.close()
    assert verify(tmp_path / "audit.jsonl").ok


def test_rejected_and_edited_plans(robot, tmp_path):
    op = make(robot, tmp_path)
    first = op.propose("client", "pick up the red block and lift it up to the target")
    op.reject(first.plan.digest, "not now", "alice")
    with pytest.raises(ApprovalError, match="rejected"):
        op.execute("client", first.plan.digest)
    edited = op.edit("client", first.plan.digest, "set the approach height to 12 cm")
    assert edited.plan.digest != first.plan.digest and edited.parent == first.plan.digest
    assert op.plans.get(edited.plan.digest).status == "awaiting_approval"
    op.close()


def test_preview_is_what_the_approval_holds_the_scene_to(tmp_path):
    from hammr.sim import MujocoBackend

    op = Operator(MujocoBackend(), audit=AuditLog(tmp_path / "audit.jsonl"))
    command = "pick up the red block and lift it up to the target"
    op.load_task("client", "pick_and_lift", seed=0, variation=0)
    digest = op.propose("client", command).plan.digest
    shown = op.preview(digest)
    assert shown.plan_digest == digest and shown.image is not None
    assert differences(shown, shown) == []
    cube = shown.objects[0]
    moved = shown.model_dump()
    moved["objects"][0]["position"] = (cube.position[0] + 0.05, *cube.position[1:])
    moved.pop("digest")
    assert "moved 5.0 cm" in differences(shown, GroundedPlan.model_validate(moved))[0]

    op.approve(digest, "alice", grounded_digest=shown.digest)
    result = op.execute("client", digest)
    assert result.executed and result.approved.grounded is not None

    assert op.propose("client", command).status == "awaiting_approval"  # asked anew
    op.load_task("client", "pick_and_lift", seed=0, variation=0)
    seen = op.preview(digest)
    op.approve(digest, "alice", grounded_digest=seen.digest)
    op.load_task("client", "pick_and_lift", seed=1, variation=0)  # the scene changed
    before = op.state().tool_position
    with pytest.raises(ApprovalError, match="no longer matches"):
        op.execute("client", digest)
    assert np.allclose(op.state().tool_position, before)
    op.close()


def test_closing_frees_the_backends_renderer_on_the_robot_thread(tmp_path, monkeypatch):
    # The renderer's GL context is current on the robot thread; freed from any other thread
    # (when the backend is collected after the thread ended) it raises EGL_BAD_ACCESS.
    import functools
    import gc
    import sys

    from hammr.sim import MujocoBackend

    unraisable: list[object] = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    backend = MujocoBackend()
    op = Operator(backend, audit=AuditLog(tmp_path / "audit.jsonl"))
    op.load_task("client", "reach_target", seed=0, variation=0)
    observe = functools.partial(backend.get_camera_observation, backend.cameras()[0])
    op.call(observe)
    op.close()
    del backend, op, observe
    gc.collect()
    assert unraisable == []


def test_manual_session_bounds_and_speed_cap(robot, tmp_path):
    op = make(robot, tmp_path)
    with pytest.raises(ApprovalError, match="manual session"):
        op.move("client", [0.4, 0.0, 0.2])
    with pytest.raises(ApprovalError, match="manual session"):
        op.gripper("client", "close")
    op.open_manual_session(Bounds((0.2, -0.3, 0.05), (0.6, 0.3, 0.5)), 0.1, "alice")
    with pytest.raises(ApprovalError, match="outside"):
        op.move("client", [0.7, 0.0, 0.2])
    op.move("client", [0.4, 0.0, 0.2], speed=0.5)
    op.gripper("client", "close")
    assert robot.motions == [("move", 0.1), ("gripper", "close")]
    op.close_manual_session("alice")
    with pytest.raises(ApprovalError):
        op.move("client", [0.4, 0.0, 0.2])
    op.close()


def test_one_controller_stop_and_ungated_audit(robot, tmp_path):
    op = make(robot, tmp_path, gated=False)
    op.move("client-a", [0.4, 0.0, 0.2])
    with pytest.raises(ControlError, match="controlled by client-a"):
        op.move("client-b", [0.4, 0.0, 0.2])
    op.stop("client-b")  # anyone may stop
    assert robot.stops == 1
    assert op.backend.move_to_position([0.4, 0.0, 0.25]).stopped  # a stopped run never resumes
    op.lease.release("client-a")
    record = op.propose("client-b", "reach the red target")
    assert not op.execute("client-b", record.plan.digest).executed  # nothing to see there
    op.close()
    log = events(tmp_path)
    assert log[0]["event"] == "operator.started" and log[0]["data"]["gated"] is False
    assert "stop" in [e["event"] for e in log]


def test_operator_channel_decides_from_another_terminal(robot, tmp_path, capsys):
    op = make(robot, tmp_path)
    path = tmp_path / "op.sock"
    channel = OperatorChannel(op, path)
    try:
        assert path.stat().st_mode & 0o777 == 0o600
        digest = op.propose("client", "reach the red target").plan.digest
        assert digest in ask(path, "pending", operator="alice")["text"]
        assert main(["--socket", str(path), "--operator", "alice", "approve", digest]) == 0
        assert "Approved" in capsys.readouterr().out
        assert op.plans.get(digest).status == "approved"
        refused = ask(path, "reject", "0" * 64, "no", operator="alice")
        assert not refused["ok"] and "No plan" in refused["error"]
        assert ask(path, "stop", operator="alice")["ok"] and robot.stops == 1
        assert ask(path, "take-over", operator="alice")["ok"]
        assert op.lease.holder == "operator alice"
    finally:
        channel.close()
        op.close()
    assert not path.exists()


def test_a_malformed_frame_or_state_is_the_backends_fault(tmp_path):
    from hammr.errors import BackendError

    class Broken(ScriptedRobot):
        def get_camera_observation(self, camera):
            obs = super().get_camera_observation(camera)
            return dataclasses.replace(obs, rgb=obs.rgb.astype(np.float64))

        def get_state(self):
            return RobotState(
                np.array([np.nan, 0.0, 0.3]), np.eye(3), 0.0, np.zeros(7), 0.08, False
            )

    op = make(Broken(), tmp_path)
    for look in (lambda: op.observe("front"), op.observe_all, op.state):
        with pytest.raises(BackendError):
            look()
    op.close()


@pytest.mark.parametrize(
    "name",
    ["x" * 10_000, "alice\nbob", "\u202ealice", "alice\x00"],
    ids=["long", "newline", "bidi", "nul"],
)
def test_a_bad_name_or_reason_is_an_input_error_in_process(robot, tmp_path, name):
    from hammr.errors import InvalidInputError

    op = make(robot, tmp_path)
    digest = op.propose("client", "reach the red target").plan.digest
    with pytest.raises(InvalidInputError):
        op.approve(digest, name)
    with pytest.raises(InvalidInputError):
        op.reject(digest, "wrong block", name)
    with pytest.raises(InvalidInputError):
        op.reject(digest, name, "alice")
    assert op.plans.get(digest).status == "awaiting_approval"
    op.close()
