"""The Motion agent looks for itself before its first motion: a stale scene handed moves nothing."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
from fake_backend import FakeBackend, Sees
from test_motion_agent import approved, cube, pick_scene, zone

from hammr.agents import MotionAgent, PerceptionAgent, SceneEstimate, SensingAgent
from hammr.agents.motion.look import Look
from hammr.approval import always_approve, request_approval
from hammr.audit import AuditLog, verify
from hammr.backend import Observation
from hammr.backend_view import ForwardingBackend
from hammr.errors import InvalidInputError
from hammr.pipeline import matching_variation
from hammr.planner import Planner
from hammr.sim import MujocoBackend

PICK = "pick up the red block and lift it up to the target"


def _events(path: Path, name: str) -> list[dict]:
    records = [json.loads(line) for line in path.read_text().splitlines()]
    return [r["data"] for r in records if r["event"] == name]


def _moved_cube() -> SceneEstimate:
    """The pick scene with its cube 5 cm further along x (base frame, m)."""
    return SceneEstimate({"red cube": (cube("red cube", (0.55, -0.1)),), "lift target": (zone(),)})


# ============================================================== with a fake world
def test_a_stale_scene_handed_moves_nothing(tmp_path) -> None:
    backend = FakeBackend(world=_moved_cube())  # the cube is really 5 cm off the scene handed
    log = tmp_path / "audit.jsonl"
    result = MotionAgent(backend, audit=AuditLog(log)).execute(approved(PICK), pick_scene())
    assert not result.success and result.halted_by == "off_plan"
    assert "5.0 cm from where the robot sees it now" in (result.error or "")
    assert backend.motions() == [] and result.sim_time == 0.0
    assert ("observe", "front") in backend.calls  # it looked for itself
    (halted,) = _events(log, "execution_halted")
    assert halted["cause"] == "off_plan" and "5.0 cm" in halted["error"]
    (looked,) = _events(log, "looked")
    assert looked["objects"]["red cube"][0]["position"][0] == pytest.approx(0.55)
    assert verify(log)


@pytest.mark.parametrize("dx", [0.021, 0.05, -0.03])
def test_each_object_handed_is_held_to_the_tolerance(dx: float) -> None:
    world = SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (zone(),)})
    handed = SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (zone(),)})
    handed.objects["lift target"][0].position[0] += dx  # only the destination is stale
    backend = FakeBackend(world=world)
    result = MotionAgent(backend).execute(approved(PICK), handed)
    assert result.halted_by == "off_plan" and backend.motions() == []
    assert "'lift target'" in (result.error or "")


def test_the_agent_moves_to_where_it_sees_the_objects() -> None:
    world = SceneEstimate({"red cube": (cube("red cube", (0.51, -0.1)),), "lift target": (zone(),)})
    backend = FakeBackend(world=world)  # 1 cm off the scene handed: within the tolerance
    result = MotionAgent(backend).execute(approved(PICK), pick_scene())
    assert result.success, result.error
    approach = next(c[1][0] for c in backend.calls if c[0] == "move")
    assert approach == pytest.approx((0.51, -0.1, 0.025 + 0.15))  # the fresh look's cube


def test_an_object_no_longer_seen_moves_nothing() -> None:
    gone = SceneEstimate({"lift target": (zone(),)})
    backend = FakeBackend(world=gone)
    result = MotionAgent(backend).execute(approved(PICK), pick_scene())
    assert result.halted_by == "off_plan" and "'red cube'" in (result.error or "")
    assert backend.motions() == []
    blind = FakeBackend()
    result = MotionAgent(blind, perception=Sees(None)).execute(approved(PICK), pick_scene())
    assert result.halted_by == "off_plan" and "nothing is located" in (result.error or "")
    assert blind.motions() == []


def test_the_agent_looks_once_with_the_perception_it_was_given() -> None:
    eyes = Sees(pick_scene())
    backend = FakeBackend()
    result = MotionAgent(backend, perception=eyes).execute(approved(PICK), pick_scene())
    assert result.success and eyes.looks == 1
    moved = len(backend.motions())
    with pytest.raises(InvalidInputError, match="SceneEstimate"):
        MotionAgent(backend, perception=eyes).execute(approved(PICK), {})  # type: ignore[arg-type]
    assert eyes.looks == 1 and len(backend.motions()) == moved  # refused before looking
    with pytest.raises(InvalidInputError, match="perception or detector"):
        MotionAgent(backend, perception=eyes, detector=object())  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="perceive"):
        MotionAgent(backend, perception=object())  # type: ignore[arg-type]


def test_with_no_scene_handed_the_agent_moves_in_what_it_sees_and_reports_it() -> None:
    seen = pick_scene()
    eyes = Sees(seen)
    backend = FakeBackend()
    looks: list[Look | None] = []
    result = MotionAgent(backend, perception=eyes, on_look=looks.append).execute(
        approved(PICK), None
    )
    assert result.success, result.error
    assert eyes.looks == 1 and result.scene is seen
    started, finished = looks
    assert started is None and finished is not None
    assert finished.scene is seen and finished.error is None and finished.seconds >= 0.0
    assert finished.sensed is not None
    assert {o.camera for o in finished.sensed.observations} == {"front"}  # the frames it took
    approach = next(c[1][0] for c in backend.calls if c[0] == "move")
    assert approach == pytest.approx((0.5, -0.1, 0.025 + 0.15))  # the cube it saw


def test_with_no_scene_handed_the_sealed_grounding_still_holds(tmp_path) -> None:
    backend = FakeBackend()
    looks: list[Look | None] = []
    log = tmp_path / "audit.jsonl"
    agent = MotionAgent(
        backend, perception=Sees(_moved_cube()), on_look=looks.append, audit=AuditLog(log)
    )
    plan = Planner().plan(PICK)
    sealed = request_approval(plan, always_approve, ground=lambda p: agent.ground(p, pick_scene()))
    result = agent.execute(sealed, None)
    assert result.halted_by == "off_plan" and "has moved 5.0 cm" in (result.error or "")
    assert backend.motions() == [] and result.scene is not None  # it saw, and refused
    assert looks[-1] is not None and looks[-1].error == result.error
    (looked,) = _events(log, "looked")
    assert looked["error"] == result.error


def test_with_no_scene_handed_a_look_that_finds_nothing_moves_nothing() -> None:
    backend = FakeBackend()
    looks: list[Look | None] = []
    agent = MotionAgent(backend, perception=Sees(None), on_look=looks.append)
    result = agent.execute(approved(PICK), None)
    assert result.halted_by == "off_plan" and "nothing is located" in (result.error or "")
    assert result.scene is None and backend.motions() == []
    assert looks[-1] is not None and looks[-1].scene is None
    assert looks[-1].sensed is not None  # the frames were taken; perception found nothing
    with pytest.raises(InvalidInputError, match="on_look"):
        MotionAgent(backend, on_look="print")  # type: ignore[arg-type]


class _BadFrames(FakeBackend):
    def get_camera_observation(self, camera: str = "front") -> Observation:
        obs = super().get_camera_observation(camera)
        return replace(obs, rgb=obs.rgb.astype(np.float64))


def test_a_malformed_frame_while_looking_is_a_fault_and_moves_nothing(tmp_path) -> None:
    backend = _BadFrames()
    log = tmp_path / "audit.jsonl"
    result = MotionAgent(backend, audit=AuditLog(log)).execute(approved(PICK), pick_scene())
    assert result.halted_by == "fault" and "uint8" in (result.error or "")
    assert backend.motions() == [] and backend.stopped.is_set()
    assert _events(log, "execution_halted")[0]["cause"] == "fault"


# ============================================================== in the simulator
class _Counting(ForwardingBackend):
    """The simulator, with every motion command that reaches it counted."""

    __slots__ = ("inner", "motions")

    def __init__(self, inner: MujocoBackend) -> None:
        self.inner = inner
        self.motions: list[str] = []

    def _forwarded(self) -> MujocoBackend:
        return self.inner

    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        self.motions.append("move")
        return super().move_to_position(position, **kw)

    def control_gripper(self, action):  # type: ignore[no-untyped-def]
        self.motions.append(action)
        return super().control_gripper(action)


def _shift_cube(sim: MujocoBackend, dx: float) -> None:
    """Someone moves the task's cube by ``dx`` m along x (the simulator's own state)."""
    episode = sim._episode
    assert episode is not None
    body = next(o.body for o in episode.layout.objects.values() if o.kind == "cube")
    address = episode.model.jnt_qposadr[episode.model.body(body).jntadr[0]]
    episode.data.qpos[address] += dx
    mujoco.mj_forward(episode.model, episode.data)


def test_a_cube_moved_after_approval_is_refused_by_the_agent_itself(tmp_path) -> None:
    sim = MujocoBackend(width=320, height=240)
    try:
        robot = _Counting(sim)
        plan = Planner().plan(PICK)
        task = sim.load_task(plan.task, seed=0, variation=matching_variation(sim, plan))
        observations = SensingAgent(robot).capture(task).observations
        perception = PerceptionAgent(gripper=robot.gripper, capabilities=robot.capabilities)
        stale = perception.perceive(observations, plan, task=task, state=robot.get_state())
        log = AuditLog(tmp_path / "audit.jsonl")
        agent = MotionAgent(robot, audit=log)
        sealed = request_approval(
            plan, always_approve, ground=lambda p: agent.ground(p, stale), audit=log
        )
        _shift_cube(sim, 0.05)  # after approval, the cube is moved 5 cm
        result = agent.execute(sealed, stale, task=task)
        assert not result.success and result.halted_by == "off_plan", result.error
        assert "moved" in (result.error or "") and robot.motions == []
        assert result.sim_time == 0.0
        (halted,) = _events(tmp_path / "audit.jsonl", "execution_halted")
        assert halted["cause"] == "off_plan"
    finally:
        sim.close()
