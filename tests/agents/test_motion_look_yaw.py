"""The Motion agent's own look holds each object's yaw, not only its position, to what was
shown: an object turned after approval moves nothing, modulo the object's symmetry."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from fake_backend import FakeBackend, Sees
from test_motion_agent import approved, cube, pick_scene, zone

from hammr.agents import MotionAgent, SceneEstimate
from hammr.approval import Decision, always_approve, request_approval
from hammr.audit import AuditLog, verify
from hammr.grounded import DEFAULT_YAW_TOLERANCE
from hammr.perception.ground import Object3D
from hammr.pipeline import run
from hammr.planner import Planner
from hammr.sim import MujocoBackend

PICK = "pick up the red block and lift it up to the target"
RUBBISH = "put the rubbish in the bin"


def _events(path: Path, name: str) -> list[dict]:
    records = [json.loads(line) for line in path.read_text().splitlines()]
    return [r["data"] for r in records if r["event"] == name]


def _turned(degrees: float) -> SceneEstimate:
    """The pick scene with its cube (yaw 0.3 rad in the scene handed) turned about +z."""
    yaw = 0.3 + math.radians(degrees)
    return SceneEstimate(
        {"red cube": (cube("red cube", (0.5, -0.1), yaw=yaw),), "lift target": (zone(),)}
    )


def _commanded_yaws(backend: FakeBackend) -> list[float | None]:
    """The tool yaw (rad) of every move command the backend received, in order."""
    return [c[1][1] for c in backend.calls if c[0] == "move"]  # type: ignore[index]


# ============================================================== the scene handed
@pytest.mark.parametrize("degrees", [45.0, 30.0, -20.0, 12.0, 135.0, -60.0])
def test_a_cube_turned_off_the_scene_handed_moves_nothing(tmp_path, degrees: float) -> None:
    backend = FakeBackend(world=_turned(degrees))
    log = tmp_path / "audit.jsonl"
    result = MotionAgent(backend, audit=AuditLog(log)).execute(approved(PICK), pick_scene())
    assert result.halted_by == "off_plan" and backend.motions() == []
    off = abs((degrees + 45.0) % 90.0 - 45.0)  # a cube's faces repeat every quarter turn
    assert f"turned {off:.0f} deg" in (result.error or ""), result.error
    assert "'red cube'" in (result.error or "")
    (looked,) = _events(log, "looked")
    assert looked["error"] == result.error and "turned" in looked["error"]
    assert verify(log)


@pytest.mark.parametrize("degrees", [0.0, 5.0, -8.0, 90.0, -90.0, 180.0, 93.0])
def test_a_cube_turned_within_its_symmetry_and_the_tolerance_moves(degrees: float) -> None:
    backend = FakeBackend(world=_turned(degrees))
    result = MotionAgent(backend).execute(approved(PICK), pick_scene())
    assert result.success, result.error


def test_a_destination_turned_off_the_scene_handed_moves_nothing() -> None:
    plate = Object3D(
        "lift target",
        np.array([0.45, 0.1, 0.25]),
        0.29,
        0.2,
        np.array([0.08, 0.08, 0.08]),
        0.9,
        None,
        ("front",),
        "plate",
    )
    handed = SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (plate,)})
    turned = Object3D(**{**plate.__dict__, "yaw": 0.2 + math.radians(25.0)})
    world = SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (turned,)})
    backend = FakeBackend(world=world)
    result = MotionAgent(backend).execute(approved(PICK), handed)
    assert result.halted_by == "off_plan" and backend.motions() == []
    assert "'lift target'" in (result.error or "") and "turned 25 deg" in (result.error or "")


def test_a_round_object_has_no_yaw_to_hold() -> None:
    world = SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (zone(),)})
    assert world.objects["lift target"][0].yaw is None
    result = MotionAgent(FakeBackend(world=world)).execute(approved(PICK), pick_scene())
    assert result.success, result.error


# ============================================================== an elongated object
def _rubbish(yaw: float, size: tuple[float, float]) -> Object3D:
    return Object3D(
        "rubbish",
        np.array([0.5, -0.1, 0.02]),
        0.04,
        yaw,
        np.array([*size, 0.04]),
        0.9,
        "silver",
        ("front",),
        "rubbish",
    )


def _bin() -> Object3D:
    return Object3D(
        "bin",
        np.array([0.45, 0.2, 0.05]),
        0.1,
        0.1,
        np.array([0.2, 0.2, 0.1]),
        0.9,
        None,
        ("front",),
        "bin",
    )


def _rubbish_scene(yaw: float, size: tuple[float, float] = (0.065, 0.1)) -> SceneEstimate:
    return SceneEstimate({"rubbish": (_rubbish(yaw, size),), "bin": (_bin(),)})


def test_an_elongated_object_turned_a_quarter_turn_moves_nothing() -> None:
    backend = FakeBackend(world=_rubbish_scene(0.4 + math.pi / 2))  # its long side now across
    result = MotionAgent(backend).execute(approved(RUBBISH), _rubbish_scene(0.4))
    assert result.halted_by == "off_plan" and backend.motions() == []
    assert "'rubbish'" in (result.error or "") and "turned 90 deg" in (result.error or "")


@pytest.mark.parametrize(
    "yaw, size",
    [
        (0.4 + math.pi, (0.065, 0.1)),  # half a turn: the same footprint
        (0.4 - math.pi / 2, (0.1, 0.065)),  # the same footprint, its sides told the other way
        (0.4 + math.radians(6.0), (0.066, 0.098)),
    ],
)
def test_an_elongated_object_with_the_same_footprint_moves(
    yaw: float, size: tuple[float, float]
) -> None:
    backend = FakeBackend(world=_rubbish_scene(yaw, size))
    result = MotionAgent(backend).execute(approved(RUBBISH), _rubbish_scene(0.4))
    assert result.success, result.error


# ============================================================== the sealed grounding
def test_with_no_scene_handed_a_turn_off_the_sealed_grounding_moves_nothing(tmp_path) -> None:
    backend = FakeBackend()
    log = tmp_path / "audit.jsonl"
    agent = MotionAgent(backend, perception=Sees(_turned(40.0)), audit=AuditLog(log))
    plan = Planner().plan(PICK)
    sealed = request_approval(plan, always_approve, ground=lambda p: agent.ground(p, pick_scene()))
    assert sealed.grounded is not None
    result = agent.execute(sealed, None)
    assert result.halted_by == "off_plan" and backend.motions() == []
    assert "red cube#1 has turned 40 deg since the plan was approved" in (result.error or "")
    (looked,) = _events(log, "looked")
    assert looked["error"] == result.error


def test_within_the_yaw_tolerance_the_arm_grasps_at_the_yaw_approved() -> None:
    backend = FakeBackend()
    within = math.degrees(DEFAULT_YAW_TOLERANCE) * 0.6
    agent = MotionAgent(backend, perception=Sees(_turned(within)))
    plan = Planner().plan(PICK)
    sealed = request_approval(plan, always_approve, ground=lambda p: agent.ground(p, pick_scene()))
    assert sealed.grounded is not None
    (shown,) = {s.yaw for s in sealed.grounded.steps if s.yaw is not None}
    result = agent.execute(sealed, None)
    assert result.success, result.error
    commanded = _commanded_yaws(backend)
    assert commanded and commanded == pytest.approx([shown] * len(commanded))  # as approved


def test_the_grounded_text_says_the_yaw_is_held() -> None:
    agent = MotionAgent(FakeBackend())
    grounded = agent.ground(Planner().plan(PICK), pick_scene())
    text = grounded.to_text()
    assert f"turned by more than {math.degrees(DEFAULT_YAW_TOLERANCE):.0f} deg" in text
    assert "red cube#1" in text and "yaw 17 deg" in text  # the yaw sealed, shown


# ============================================================== in the simulator
def _turn_cube(sim: MujocoBackend, degrees: float) -> None:
    """Someone turns the task's cube about +z by ``degrees`` (the simulator's own state)."""
    episode = sim._episode
    assert episode is not None
    body = next(o.body for o in episode.layout.objects.values() if o.kind == "cube")
    address = episode.model.jnt_qposadr[episode.model.body(body).jntadr[0]]
    q = episode.data.qpos[address + 3 : address + 7].copy()
    turn = np.zeros(4)
    mujoco.mju_axisAngle2Quat(turn, np.array([0.0, 0.0, 1.0]), math.radians(degrees))
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, turn, q)
    episode.data.qpos[address + 3 : address + 7] = out
    mujoco.mj_forward(episode.model, episode.data)


class _TurnsWhileDeciding:
    """Approves, but the cube is turned while the person looks at the grounded plan."""

    name = "alice"

    def __init__(self, sim: MujocoBackend, degrees: float) -> None:
        self.sim, self.degrees = sim, degrees

    def __call__(self, plan):  # type: ignore[no-untyped-def]
        return Decision.approve("alice")

    def review_grounded(self, plan, grounded):  # type: ignore[no-untyped-def]
        _turn_cube(self.sim, self.degrees)
        return Decision.approve("alice")


@pytest.mark.parametrize("degrees, refused", [(45.0, True), (25.0, True), (90.0, False)])
def test_a_cube_turned_while_the_person_decides(tmp_path, degrees: float, refused: bool) -> None:
    sim = MujocoBackend(width=320, height=240)
    try:
        log = tmp_path / "audit.jsonl"
        approver = _TurnsWhileDeciding(sim, degrees)
        result = run(PICK, approve=approver, backend=sim, audit=AuditLog(log), seed=0)
        assert result.execution is not None
        if refused:
            assert result.execution.halted_by == "off_plan", result.execution.error
            assert result.sim_time == 0.0  # nothing moved
            assert not any(o.success for o in result.execution.outcomes)
            assert "turned" in (result.execution.error or "")
            assert "turned" in _events(log, "looked")[-1]["error"]
        else:  # a quarter turn leaves a cube's faces where they were
            assert result.execution.halted_by is None, result.execution.error
            assert result.executed
    finally:
        sim.close()


def test_a_look_that_sees_no_finite_yaw_moves_nothing() -> None:
    world = _turned(0.0)
    bad = world.objects["red cube"][0]
    world.objects["red cube"] = (Object3D(**{**bad.__dict__, "yaw": math.nan}),)
    backend = FakeBackend(world=world)
    result = MotionAgent(backend).execute(approved(PICK), pick_scene())
    assert result.halted_by == "off_plan" and backend.motions() == []
    assert "no finite yaw" in (result.error or "")
