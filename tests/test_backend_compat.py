"""adapt(): version-1 backends wrapped where safe, refused where not, never silently."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from hammr.agents import MotionAgent, SceneEstimate
from hammr.approval import always_approve
from hammr.audit import AuditLog
from hammr.backend import (
    PROTOCOL_VERSION,
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    Observation,
    RobotBackend,
    RobotState,
    TaskInfo,
)
from hammr.backend_compat import VersionOneAdapter, adapt
from hammr.errors import InvalidInputError
from hammr.perception.ground import Object3D
from hammr.pipeline import run

HAND = GripperGeometry(0.08, 0.02, 0.02, 0.01, 0.09, 0.025, 0.045)
PICK = "pick up the red block and lift it up to the target"


class OldBackend:
    """A version-1 backend: no gripper, capabilities, stop, reachable or task_variations."""

    tip_offset = 0.01

    def __init__(self) -> None:
        self.position = np.array([0.4, 0.0, 0.4])
        self.yaw = 0.0
        self.closed = False
        self.moves: list[tuple[tuple[float, ...], float | None]] = []

    def load_task(self, name, *, seed=None, variation=None):
        return TaskInfo(name, 0, 1, {}, ("do it",), seed)

    def cameras(self):
        return ("front",)

    def get_camera_observation(self, camera="front"):
        h = w = 4
        return Observation(
            camera,
            np.zeros((h, w, 3), np.uint8),
            np.ones((h, w), np.float32),
            np.zeros((h, w, 3), np.float32),
            np.eye(3),
            np.eye(4),
        )

    def move_to_position(self, position, *, yaw=None, speed=None):  # no approach
        self.position = np.asarray(position, dtype=float)
        self.yaw = self.yaw if yaw is None else float(yaw)
        self.moves.append((tuple(self.position), yaw))
        return MoveResult(True, self.position.copy(), 0.0, 1, 0.1)

    def control_gripper(self, action):
        self.closed = action == "close"
        return GripperResult(action, self._gap(), self.closed, 1, 0.1)

    def _gap(self) -> float:
        return 0.05 if self.closed else 0.08

    def get_state(self):
        return RobotState(
            self.position.copy(), np.eye(3), self.yaw, np.zeros(7), self._gap(), self.closed
        )

    def task_success(self) -> bool:
        return True


def _scene() -> SceneEstimate:
    centre = np.array([0.5, -0.1, 0.025])
    cube = Object3D("red cube", centre, 0.05, 0.3, np.full(3, 0.05), 0.9, "red", ("front",))
    zone = Object3D(
        "lift target",
        np.array([0.45, 0.1, 0.25]),
        0.29,
        None,
        np.full(3, 0.08),
        0.9,
        None,
        (),
        "zone",  # a region, not a body: free moves need not keep clear of it
    )
    return SceneEstimate({"red cube": (cube,), "lift target": (zone,)})


def test_a_version_one_backend_of_unknown_gripper_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="does not say what gripper"):
        adapt(OldBackend())


def test_a_version_one_backend_is_wrapped_with_safe_defaults(tmp_path, caplog) -> None:
    log = AuditLog(tmp_path / "audit.jsonl")
    with caplog.at_level(logging.WARNING, logger="hammr.backend_compat"):
        robot = adapt(OldBackend(), gripper=HAND, audit=log)
    assert isinstance(robot, VersionOneAdapter) and isinstance(robot, RobotBackend)
    assert robot.protocol_version == PROTOCOL_VERSION and robot.gripper is HAND
    assert robot.capabilities == Capabilities()  # top-down, any wrist yaw
    assert robot.task_variations("pick_and_lift") == ()
    assert robot.reachable([0.5, 0.0, 0.1]).reachable
    with pytest.raises(InvalidInputError):
        robot.reachable([0.5, float("nan"), 0.1])
    with pytest.raises(InvalidInputError, match="downward tool only"):
        robot.move_to_position([0.5, 0.0, 0.1], approach=(0.0, 0.7071, -0.7071))
    assert robot.move_to_position([0.5, 0.0, 0.1], approach=(0.0, 0.0, -1.0)).success
    assert any("no stop()" in r.getMessage() for r in caplog.records)  # said once, on adapting
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="hammr.backend_compat"):
        robot.stop()  # cannot halt: said again, never silent
    assert any("cannot be halted" in r.getMessage() for r in caplog.records)
    events = [line for line in (tmp_path / "audit.jsonl").read_text().splitlines()]
    assert any('"backend_adapted"' in e and "no stop()" in e for e in events)
    assert any('"stop_unavailable"' in e for e in events)
    assert robot.scorer is not None and robot.scorer.task_success()  # for an evaluation only
    assert adapt(robot) is robot


def test_a_version_two_backend_is_returned_unchanged() -> None:
    from hammr.sim import MujocoBackend

    sim = MujocoBackend(render=False)
    assert adapt(sim) is sim


def test_no_backend_at_all_is_refused_before_anyone_is_asked() -> None:
    asked: list[object] = []

    def approver(plan):
        asked.append(plan)
        return always_approve(plan)

    with pytest.raises(InvalidInputError, match="not a robot backend"):
        run(PICK, approve=approver, backend=object())  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="does not say what gripper"):
        run(PICK, approve=approver, backend=OldBackend())  # type: ignore[arg-type]
    assert asked == []
    with pytest.raises(InvalidInputError, match="not a robot backend"):
        MotionAgent(object())  # type: ignore[arg-type]


def test_claims_it_cannot_keep_are_refused() -> None:
    class Newer(OldBackend):
        protocol_version = PROTOCOL_VERSION + 1

    class HalfTwo(OldBackend):
        protocol_version = 2

    with pytest.raises(InvalidInputError, match="Upgrade hammr"):
        adapt(Newer(), gripper=HAND)
    with pytest.raises(InvalidInputError, match="lacks gripper, capabilities"):
        adapt(HalfTwo(), gripper=HAND)


def test_an_adapted_backend_runs_the_pipeline(monkeypatch) -> None:
    scene = _scene()
    monkeypatch.setattr("hammr.pipeline.PerceptionAgent.perceive", lambda self, o, p, **_: scene)
    old = OldBackend()
    robot = adapt(old, gripper=HAND)
    result = run(PICK, approve=always_approve, backend=robot)
    assert result.executed and result.solved is None and result.success  # no scorer was given
    assert old.moves and old.moves[0][0] == pytest.approx((0.5, -0.1, 0.175))


def test_a_version_one_backends_own_malformed_reachable_answer_is_its_fault() -> None:
    from hammr.backend import Reachability
    from hammr.errors import BackendError

    class Answers(OldBackend):
        def reachable(self, position, *, yaw=None, approach=None):  # type: ignore[no-untyped-def]
            return Reachability("no", "beyond the joint limits")  # type: ignore[arg-type]

    robot = adapt(Answers(), gripper=HAND)
    with pytest.raises(BackendError, match="reachable is 'no'"):
        robot.reachable([0.5, 0.0, 0.1])
