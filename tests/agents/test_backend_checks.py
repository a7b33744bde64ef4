"""A malformed answer of the backend is its fault: run() ends in a failed, recorded episode."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from fake_backend import FakeBackend
from test_motion_agent import pick_scene

from hammr.approval import always_approve
from hammr.audit import verify
from hammr.backend import MoveResult, Observation, Reachability, RobotState
from hammr.backend_checks import checked_observation, checked_state
from hammr.errors import BackendError, InvalidInputError
from hammr.pipeline import run

PICK = "pick up the red block and lift it up to the target"


def _good() -> Observation:
    return FakeBackend().get_camera_observation("front")


def _nan_k(o: Observation) -> Observation:
    k = o.intrinsics.copy()
    k[0, 0] = np.nan
    return replace(o, intrinsics=k)


def _reflected(o: Observation) -> Observation:
    t = o.T_base_camera.copy()
    t[:3, :3] = np.diag([1.0, 1.0, -1.0])
    return replace(o, T_base_camera=t)


def _nan_points(o: Observation) -> Observation:
    points = o.points.copy()
    points[0, 0] = np.nan  # where a depth was measured
    return replace(o, points=points)


MALFORMED = {
    "None": lambda o: None,
    "a dict": lambda o: {"rgb": o.rgb},
    "another camera": lambda o: replace(o, camera="overhead"),
    "rgb of the wrong shape": lambda o: replace(o, rgb=o.rgb[..., :2]),
    "float64 rgb": lambda o: replace(o, rgb=o.rgb.astype(np.float64)),
    "rgb as a list": lambda o: replace(o, rgb=o.rgb.tolist()),
    "an empty image": lambda o: replace(o, rgb=o.rgb[:0]),
    "depth of the wrong shape": lambda o: replace(o, depth=o.depth[:2]),
    "float64 depth": lambda o: replace(o, depth=o.depth.astype(np.float64)),
    "NaN depth": lambda o: replace(o, depth=np.full_like(o.depth, np.nan)),
    "negative depth": lambda o: replace(o, depth=-o.depth),
    "points of the wrong shape": lambda o: replace(o, points=o.points[..., :2]),
    "NaN points where depth was measured": _nan_points,
    "NaN intrinsics": _nan_k,
    "intrinsics of the wrong shape": lambda o: replace(o, intrinsics=np.eye(4)),
    "a camera pose of the wrong shape": lambda o: replace(o, T_base_camera=np.eye(3)),
    "a reflected camera pose": _reflected,
    "a robot mask of the wrong dtype": lambda o: replace(
        o, robot_mask=np.zeros(o.depth.shape, np.uint8)
    ),
}


@pytest.mark.parametrize("kind", list(MALFORMED))
def test_a_malformed_observation_is_the_backends_fault(kind: str) -> None:
    with pytest.raises(BackendError, match="malformed observation for camera 'front'"):
        checked_observation(MALFORMED[kind](_good()), "front")


def test_a_well_formed_observation_passes_unchanged() -> None:
    good = _good()
    assert checked_observation(good, "front") is good
    masked = replace(good, robot_mask=np.zeros(good.depth.shape, bool))
    assert checked_observation(masked, "front") is masked


def test_a_malformed_state_is_the_backends_fault() -> None:
    good = FakeBackend().get_state()
    assert checked_state(good) is good
    for bad in (
        None,
        replace(good, tool_position=np.array([np.nan, 0.0, 0.0])),
        replace(good, tool_rotation=np.eye(2)),
        replace(good, tool_yaw=float("inf")),
        replace(good, gripper_opening="wide"),
        replace(good, holding="yes"),
    ):
        with pytest.raises(BackendError, match="get_state"):
            checked_state(bad)
    assert isinstance(good, RobotState)


class _Malformed(FakeBackend):
    """Answers its ``bad_from``-th camera call and those after it with a malformed frame."""

    def __init__(self, kind: str, bad_from: int = 1) -> None:
        super().__init__()
        self.kind = kind
        self.bad_from = bad_from
        self.observed = 0

    def get_camera_observation(self, camera: str = "front"):  # type: ignore[no-untyped-def]
        obs = super().get_camera_observation(camera)
        self.observed += 1
        return MALFORMED[self.kind](obs) if self.observed >= self.bad_from else obs


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.mark.parametrize("grounded", [True, False])
@pytest.mark.parametrize("kind", list(MALFORMED))
def test_run_ends_a_malformed_observation_in_a_failed_recorded_episode(
    kind: str, grounded: bool, tmp_path
) -> None:
    backend = _Malformed(kind)
    log = tmp_path / "audit.jsonl"
    result = run(
        "reach the red target",
        approve=always_approve,
        backend=backend,
        audit=log,
        grounded=grounded,
    )  # never raises
    assert not result.success and not result.executed
    assert "malformed observation" in (result.error or "")
    assert backend.motions() == [] and backend.stopped.is_set()
    halted = [r["data"] for r in _records(log) if r["event"] == "execution_halted"]
    assert halted and halted[0]["cause"] == "fault"
    assert "malformed observation" in halted[0]["error"]
    assert verify(log)


def test_a_malformed_state_while_looking_is_a_failed_recorded_episode(tmp_path) -> None:
    class NaNState(FakeBackend):
        def get_state(self) -> RobotState:
            return replace(super().get_state(), tool_rotation=np.full((3, 3), np.nan))

    backend = NaNState()
    log = tmp_path / "audit.jsonl"
    result = run("reach the red target", approve=always_approve, backend=backend, audit=log)
    assert not result.success and "get_state" in (result.error or "")
    assert backend.motions() == [] and backend.stopped.is_set()
    assert any(r["event"] == "execution_halted" for r in _records(log))


@pytest.mark.parametrize("kind", ["None", "float64 rgb", "NaN intrinsics"])
def test_a_malformed_frame_in_the_motion_agents_look_is_a_fault(kind: str, monkeypatch, tmp_path):  # type: ignore[no-untyped-def]
    scene = pick_scene()
    monkeypatch.setattr(
        "hammr.pipeline.PerceptionAgent.perceive", lambda self, obs, plan, **_: scene
    )
    backend = _Malformed(kind, bad_from=2)  # looked at well before approval, badly after
    log = tmp_path / "audit.jsonl"
    result = run(PICK, approve=always_approve, backend=backend, audit=log)
    assert result.approved is not None and result.execution is not None
    assert result.execution.halted_by == "fault" and "malformed observation" in (result.error or "")
    assert backend.motions() == [] and backend.stopped.is_set()
    halted = [r["data"] for r in _records(log) if r["event"] == "execution_halted"]
    assert halted[0]["cause"] == "fault" and verify(log)


def test_a_camera_the_backend_lists_but_refuses_is_its_fault(tmp_path) -> None:
    class Refusing(FakeBackend):
        def get_camera_observation(self, camera: str = "front"):  # type: ignore[no-untyped-def]
            raise InvalidInputError(f"camera {camera!r} is not ready")

    log = tmp_path / "audit.jsonl"
    result = run("reach the red target", approve=always_approve, backend=Refusing(), audit=log)
    assert not result.success and "refused to capture" in (result.error or "")
    assert any(r["event"] == "execution_halted" for r in _records(log))


def test_a_malformed_frame_in_a_look_between_stack_cycles_halts_as_a_fault(tmp_path) -> None:
    from test_motion_agent import _stack_scene, approved, cube

    from hammr.agents import MotionAgent, SensingAgent
    from hammr.audit import AuditLog

    backend = _Malformed("float64 rgb", bad_from=2)  # the agent's own look is the first frame
    sensing = SensingAgent(backend)

    def relocate(plan, scene):  # type: ignore[no-untyped-def]
        sensing.capture()  # as run()'s relocate does: capture every camera, then perceive
        return scene

    blocks = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2)])
    log = tmp_path / "audit.jsonl"
    result = MotionAgent(backend, audit=AuditLog(log), relocate=relocate).execute(
        approved("stack 2 green blocks"), _stack_scene(blocks)
    )
    assert result.halted_by == "fault" and "malformed observation" in (result.error or "")
    assert backend.stopped.is_set()
    assert not any(r["event"] == "relocate_failed" for r in _records(log))


# ======================================= what a backend says about itself and its reach
BAD_TOLERANCES = [1.0, 0.0201, 0.0, -0.005, float("nan"), float("inf"), "0.005", True, None]


@pytest.mark.parametrize("tolerance", BAD_TOLERANCES)
def test_a_position_tolerance_a_backend_may_not_state_is_its_fault(tolerance: object) -> None:
    from hammr.backend import Capabilities
    from hammr.backend_checks import MAX_POSITION_TOLERANCE, checked_capabilities

    good = Capabilities(position_tolerance=MAX_POSITION_TOLERANCE)
    assert checked_capabilities(good) is good
    with pytest.raises(BackendError, match="position_tolerance"):
        checked_capabilities(replace(good, position_tolerance=tolerance))  # type: ignore[arg-type]


def test_malformed_capabilities_are_the_backends_fault() -> None:
    from hammr.backend import Capabilities
    from hammr.backend_checks import checked_capabilities

    good = Capabilities()
    for bad in (
        None,
        {"position_tolerance": 0.005},
        replace(good, approach="sideways"),  # type: ignore[arg-type]
        replace(good, max_tilt=float("nan")),
        replace(good, yaw_range=(1.0, -1.0)),
        replace(good, yaw_range=(0.0, "pi")),  # type: ignore[arg-type]
        replace(good, default_speed=0.0),
        replace(good, max_speed=float("inf")),
        replace(good, default_speed=2.0, max_speed=1.0),
    ):
        with pytest.raises(BackendError, match="capabilities"):
            checked_capabilities(bad)


class _Lax(FakeBackend):
    """States ``tolerance`` and never moves (its results truthfully say where the tool is)."""

    def __init__(self, tolerance: object) -> None:
        super().__init__()
        self.tolerance = tolerance

    @property
    def capabilities(self):  # type: ignore[no-untyped-def]
        return replace(super().capabilities, position_tolerance=self.tolerance)

    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        self.moves += 1
        self.calls.append(("move", tuple(position)))
        return MoveResult(True, self.position.copy(), 0.0, 1, 0.01)


@pytest.mark.parametrize("grounded", [True, False])
@pytest.mark.parametrize("tolerance", [1.0, 0.05, float("nan")])
def test_run_refuses_a_backend_stating_too_wide_a_tolerance_before_anything_moves(
    tolerance: float, grounded: bool, tmp_path
) -> None:
    backend = _Lax(tolerance)
    log = tmp_path / "audit.jsonl"
    result = run(
        "reach the red target",
        approve=always_approve,
        backend=backend,
        audit=log,
        grounded=grounded,
    )
    assert not result.success and not result.executed
    assert "position_tolerance" in (result.error or "")
    assert backend.moves == 0
    halted = [r["data"] for r in _records(log) if r["event"] == "execution_halted"]
    assert halted and halted[0]["cause"] == "fault" and verify(log)


def test_a_tolerance_widened_after_the_motion_agent_was_made_is_a_fault() -> None:
    from test_motion_agent import approved, cube

    from hammr.agents import MotionAgent, SceneEstimate

    backend = _Lax(0.005)
    agent = MotionAgent(backend)
    backend.tolerance = 1.0  # widened once the agent has looked at it
    scene = SceneEstimate({"red sphere": (cube("red sphere", (0.5, 0.1)),)})
    result = agent.execute(approved("reach the red target"), scene)
    assert result.halted_by == "fault" and "position_tolerance" in (result.error or "")
    assert backend.moves == 0 and backend.stopped.is_set()


MALFORMED_REACH = {
    "a string no": lambda: Reachability("no", "joint limits"),
    "a string yes": lambda: Reachability("yes"),
    "a number": lambda: Reachability(1),
    "None": lambda: None,
    "a bool": lambda: True,
    "a reason that is no sentence": lambda: Reachability(False, 3),
    "an assist that is no phrase": lambda: Reachability(True, None, ["swivel"]),
}


class _BadReach(FakeBackend):
    def __init__(self, kind: str) -> None:
        super().__init__()
        self.kind = kind
        self.asked = 0

    def reachable(self, position, *, yaw=None, approach=None):  # type: ignore[no-untyped-def]
        self.asked += 1
        return MALFORMED_REACH[self.kind]()


@pytest.mark.parametrize("kind", list(MALFORMED_REACH))
def test_a_malformed_reachability_answer_is_the_backends_fault(kind: str) -> None:
    from hammr.backend_checks import checked_reachability

    for good in (Reachability(True), Reachability(False, "too far"), Reachability(True, None, "x")):
        assert checked_reachability(good) is good
    with pytest.raises(BackendError, match="reachable"):
        checked_reachability(MALFORMED_REACH[kind]())


@pytest.mark.parametrize("grounded", [True, False])
@pytest.mark.parametrize("kind", ["a string no", "a number", "None"])
def test_run_ends_a_malformed_reachability_answer_in_a_failed_recorded_episode(
    kind: str, grounded: bool, tmp_path, monkeypatch
) -> None:
    scene = pick_scene()
    monkeypatch.setattr(
        "hammr.pipeline.PerceptionAgent.perceive", lambda self, obs, plan, **_: scene
    )
    backend = _BadReach(kind)
    log = tmp_path / "audit.jsonl"
    result = run(PICK, approve=always_approve, backend=backend, audit=log, grounded=grounded)
    assert backend.asked and backend.moves == 0  # the arm never moved on such an answer
    assert not result.success and "reachable" in (result.error or "")
    halted = [r["data"] for r in _records(log) if r["event"] == "execution_halted"]
    assert halted and halted[-1]["cause"] == "fault" and verify(log)


# ============================================ whose fault a malformed protocol_version is
@pytest.mark.parametrize("version", ["2", 2.0, None, 0, -1, True])
def test_a_backend_with_a_malformed_protocol_version_is_its_fault(
    version: object, tmp_path
) -> None:
    from hammr.backend_compat import adapt

    class Versioned(FakeBackend):
        protocol_version = version  # type: ignore[assignment]

    with pytest.raises(BackendError, match="protocol_version"):
        adapt(Versioned())
    backend = Versioned()
    log = tmp_path / "audit.jsonl"
    result = run("reach the red target", approve=always_approve, backend=backend, audit=log)
    assert not result.success and not result.executed and result.approved is None
    assert "protocol_version" in (result.error or "") and backend.motions() == []
    halted = [r["data"] for r in _records(log) if r["event"] == "execution_halted"]
    assert halted and halted[0]["cause"] == "fault" and verify(log)


def test_something_that_is_no_backend_is_still_the_callers_mistake() -> None:
    class Nothing:
        protocol_version = "2"

    with pytest.raises(InvalidInputError, match="not a robot backend"):
        run("reach the red target", approve=always_approve, backend=Nothing())


class _FailsLater(FakeBackend):
    """Answers ``name`` once well (when it is adapted), then raises or answers nonsense."""

    def __init__(self, name: str) -> None:
        super().__init__()
        self.name, self.asked = name, 0

    def task_variations(self, name: str):  # type: ignore[no-untyped-def]
        if self.name == "task_variations":
            raise RuntimeError("the cell controller is offline")
        return super().task_variations(name)

    @property
    def capabilities(self):  # type: ignore[no-untyped-def]
        self.asked += 1
        if self.name == "capabilities" and self.asked > 1:
            return replace(super().capabilities, position_tolerance=0.5)
        return super().capabilities


@pytest.mark.parametrize("name", ["task_variations", "capabilities"])
def test_a_backend_failing_before_approval_is_a_failed_recorded_episode(
    name: str, tmp_path
) -> None:
    backend = _FailsLater(name)
    log = tmp_path / "audit.jsonl"
    result = run("reach the red target", approve=always_approve, backend=backend, audit=log)
    assert not result.success and result.approved is None and backend.motions() == []
    halted = [r["data"] for r in _records(log) if r["event"] == "execution_halted"]
    assert halted and halted[0]["cause"] == "fault" and verify(log)
