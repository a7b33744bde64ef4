"""run() and the Motion agent's own look: one fresh look after approval, in either order."""

from __future__ import annotations

import inspect
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hammr.agents import PerceptionAgent, SensingAgent
from hammr.approval import always_approve
from hammr.pipeline import run
from hammr.sim import MujocoBackend

PICK = "pick up the red block and lift it up to the target"


@pytest.fixture(scope="module")
def sim() -> MujocoBackend:
    backend = MujocoBackend(width=320, height=240)
    yield backend
    backend.close()


@pytest.fixture
def counted(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """How many times any Sensing agent captured and any Perception agent perceived."""
    counts = {"capture": 0, "perceive": 0}
    capture, perceive = SensingAgent.capture, PerceptionAgent.perceive

    def counted_capture(self, *args, **kw):  # type: ignore[no-untyped-def]
        counts["capture"] += 1
        return capture(self, *args, **kw)

    def counted_perceive(self, *args, **kw):  # type: ignore[no-untyped-def]
        counts["perceive"] += 1
        return perceive(self, *args, **kw)

    monkeypatch.setattr(SensingAgent, "capture", counted_capture)
    monkeypatch.setattr(PerceptionAgent, "perceive", counted_perceive)
    return counts


def _shift_block(backend: MujocoBackend, dx: float) -> None:
    """Someone moves the task's block by ``dx`` m along x (the simulator's own state)."""
    episode = backend._episode
    assert episode is not None
    body = next(o.body for o in episode.layout.objects.values() if o.kind == "cube")
    joint = episode.model.body(body).jntadr[0]
    address = episode.model.jnt_qposadr[joint]
    episode.data.qpos[address] += dx
    mujoco.mj_forward(episode.model, episode.data)


def _events(path: Path, name: str) -> list[dict]:
    records = [json.loads(line) for line in path.read_text().splitlines()]
    return [r["data"] for r in records if r["event"] == name]


def test_after_approval_the_motion_agent_looks_once(sim, tmp_path, counted) -> None:
    log = tmp_path / "audit.jsonl"
    result = run(PICK, approve=always_approve, backend=sim, scorer=sim.scorer, seed=0, audit=log)
    assert result.success, result.error
    (looked,) = _events(log, "looked")
    assert looked["error"] is None and "red cube" in looked["objects"]
    assert len(_events(log, "perceived")) == 1  # run() perceived once, before approval
    assert counted == {"capture": 2, "perceive": 2}  # before approval, and the agent's look


def test_in_the_ungrounded_order_the_agents_look_is_the_only_look(sim, tmp_path, counted) -> None:
    log = tmp_path / "audit.jsonl"
    result = run(
        PICK,
        approve=always_approve,
        backend=sim,
        scorer=sim.scorer,
        seed=0,
        audit=log,
        grounded=False,
    )
    assert result.success, result.error
    assert counted == {"capture": 1, "perceive": 1}  # approved first, then one look
    (looked,) = _events(log, "looked")
    assert looked["error"] is None and _events(log, "perceived") == []
    assert result.scene is not None and result.execution is not None
    assert result.scene is result.execution.scene  # the scene the agent saw and moved in
    assert [o["position"] for o in looked["objects"]["red cube"]] == [
        [round(float(v), 4) for v in o.position] for o in result.scene.objects["red cube"]
    ]


def test_in_the_ungrounded_order_an_object_not_found_is_one_failed_look(tmp_path) -> None:
    backend = MujocoBackend(width=320, height=240)
    log = tmp_path / "audit.jsonl"
    try:
        backend.load_task("reach_target", seed=1)
        result = run(
            "reach the red target",
            approve=always_approve,
            backend=backend,
            audit=log,
            load_task=False,
            grounded=False,
            detector=_Blind(),
        )
    finally:
        backend.close()
    assert not result.success and result.scene is None and result.sim_time == 0.0
    assert result.approved is not None and result.execution is not None
    assert result.execution.halted_by == "off_plan" and "Nothing moves" in (result.error or "")
    (looked,) = _events(log, "looked")
    assert looked["error"] == result.error
    assert _events(log, "perception_failed") == []  # one look, recorded once


class _Blind:
    """A detector that finds nothing in any frame."""

    def detect(self, observation, prompt):  # type: ignore[no-untyped-def]
        return []


def test_a_block_moved_while_the_person_decides_is_looked_at_again_and_refused(
    sim, tmp_path
) -> None:
    log = tmp_path / "audit.jsonl"

    def meanwhile(plan):  # type: ignore[no-untyped-def]
        _shift_block(sim, 0.05)  # someone moves the block 5 cm while the plan is shown
        return always_approve(plan)

    result = run(PICK, approve=meanwhile, backend=sim, scorer=sim.scorer, seed=0, audit=log)
    (looked,) = _events(log, "looked")
    assert "has moved" in looked["error"]
    assert not result.success and result.execution is not None
    assert result.execution.halted_by == "off_plan" and "moved" in (result.error or "")
    assert result.sim_time == 0.0  # the arm never moved


def test_a_robot_moved_while_the_person_decides_is_looked_at_again(sim, tmp_path) -> None:
    log = tmp_path / "audit.jsonl"

    def meanwhile(plan):  # type: ignore[no-untyped-def]
        state = sim.get_state()
        sim.move_to_position(state.tool_position + np.array([0.0, 0.0, 0.01]))
        return always_approve(plan)

    result = run(PICK, approve=meanwhile, backend=sim, scorer=sim.scorer, seed=0, audit=log)
    (looked,) = _events(log, "looked")
    assert looked["error"] is None  # the objects are where they were shown: the agent moves
    assert len(_events(log, "execution_started")) == 1 and result.executed


def test_run_has_no_option_that_changes_nothing(sim) -> None:
    assert "relook" not in inspect.signature(run).parameters
    with pytest.raises(TypeError, match="relook"):
        run(PICK, approve=always_approve, backend=sim, seed=0, relook="full")  # type: ignore[call-arg]
