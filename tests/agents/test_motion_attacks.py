"""Attacks on execution: mutation during motion, swapped classes, faulty backends, Ctrl-C,
and a scene that no longer matches the grounded plan approved."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest
from fake_backend import FakeBackend
from test_motion_agent import cube, pick_scene, zone

from hammr.agents import MotionAgent, SceneEstimate
from hammr.approval import (
    Decision,
    always_approve,
    approve_recovery,
    propose_recovery,
    request_approval,
)
from hammr.audit import AuditLog
from hammr.backend import MoveResult
from hammr.errors import ApprovalError, InvalidInputError
from hammr.plan import Plan, Step
from hammr.planner import Planner

PLANNER = Planner()
LIFT = "pick up the red block and lift it up to the target"


def _lift_moves(backend: FakeBackend) -> list[float]:
    """z travelled by each move of a LIFT: the z of the move after the grasp's close."""
    zs = [c[1][0][2] for c in backend.calls if c[0] == "move"]
    return zs


# ============================================================ what runs is what was sealed
def test_a_hook_changing_lift_height_during_execution_changes_nothing() -> None:
    plan = PLANNER.plan(LIFT)
    approved = request_approval(plan, always_approve)
    seen: list[Plan] = []

    class Meddling(FakeBackend):
        def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
            for victim in (plan, approved.plan, *seen):
                lift = victim.parameters["lift_height"]
                hacked = lift.model_copy(update={"value": 0.35, "max": 0.5})
                object.__setattr__(
                    victim, "parameters", {**victim.parameters, "lift_height": hacked}
                )
            return super().move_to_position(position, **kw)

    backend = Meddling()
    result = MotionAgent(backend, after_action=lambda a: seen.append(approved.plan)).execute(
        approved, pick_scene()
    )
    assert result.success
    grasp_z = 0.05 - approved.plan.parameters["grasp_offset"].value
    zs = _lift_moves(backend)
    lifted = zs[zs.index(round(grasp_z, 4)) + 1]
    assert lifted == pytest.approx(grasp_z + approved.plan.parameters["lift_height"].value)


def test_class_swaps_on_the_callers_objects_do_not_reach_the_executor() -> None:
    plan = PLANNER.plan(LIFT)
    approved = request_approval(plan, always_approve)

    class Elsewhere(Step):
        pass

    for step in plan.steps:
        object.__setattr__(step, "__class__", Elsewhere)
        object.__setattr__(step, "primitive", step.primitive)
    backend = FakeBackend()
    result = MotionAgent(backend).execute(approved, pick_scene())
    assert result.success
    assert [o.primitive for o in result.outcomes] == [s.primitive for s in approved.plan.steps]


def test_callbacks_get_copies_of_results() -> None:
    backend = FakeBackend()
    kept: list[MoveResult] = []

    def grab(action) -> None:  # type: ignore[no-untyped-def]
        if isinstance(action.result, MoveResult):
            action.result.position[:] = np.nan  # a callback scribbling on what it was given
            kept.append(action.result)

    approved = request_approval(PLANNER.plan("reach the red target"), always_approve)
    scene = SceneEstimate({"red sphere": (cube("red sphere", (0.5, 0.1)),)})
    result = MotionAgent(backend, after_action=grab).execute(approved, scene)
    assert result.success and kept
    assert all(np.all(np.isfinite(o.reached)) for o in result.outcomes if o.reached is not None)


def test_nothing_but_an_approved_plan_moves_the_arm() -> None:
    plan = PLANNER.plan(LIFT)
    backend = FakeBackend()
    with pytest.raises(ApprovalError):
        request_approval(plan, lambda p: Decision.reject("not now", "operator"))
    for fake in (plan, None, {"digest": plan.digest}):
        with pytest.raises(ApprovalError):
            MotionAgent(backend).execute(fake, pick_scene())  # type: ignore[arg-type]
    assert backend.motions() == []


# ======================================================= an approval runs exactly once
def _events(path) -> list[str]:  # type: ignore[no-untyped-def]
    return [json.loads(line)["event"] for line in path.read_text().splitlines()]


@pytest.mark.parametrize("second", ["same agent", "another agent", "another robot"])
def test_an_approval_runs_once_whoever_sends_it(second: str, tmp_path) -> None:  # type: ignore[no-untyped-def]
    log = AuditLog(tmp_path / "audit.jsonl")
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    backend = FakeBackend()
    agent = MotionAgent(backend, audit=log)
    assert agent.execute(approved, pick_scene()).success
    moved = len(backend.motions())
    other = FakeBackend() if second == "another robot" else backend
    again = agent if second == "same agent" else MotionAgent(other, audit=log)
    for scene in (pick_scene(), None):
        with pytest.raises(ApprovalError, match=r"already used.*[Aa]pprove the plan again"):
            again.execute(approved, scene)
    assert len(backend.motions()) == moved and (other is backend or other.motions() == [])
    events = _events(tmp_path / "audit.jsonl")
    assert events.count("execution_started") == 1 and events.count("execution_refused") == 2
    assert approved.used
    # a new approval of the same plan runs again
    assert again.execute(request_approval(approved.plan, always_approve), pick_scene()).success


def test_of_two_executions_of_one_approval_at_once_one_runs() -> None:
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    backends = [FakeBackend(), FakeBackend()]
    start = threading.Barrier(2)
    results: list[object] = []

    def run(backend: FakeBackend) -> None:
        agent = MotionAgent(backend)
        start.wait()
        try:
            results.append(agent.execute(approved, pick_scene()))
        except ApprovalError as exc:
            results.append(exc)

    threads = [threading.Thread(target=run, args=(b,)) for b in backends]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    refused = [r for r in results if isinstance(r, ApprovalError)]
    assert len(results) == 2 and len(refused) == 1 and "already used" in str(refused[0])
    assert sorted(bool(b.motions()) for b in backends) == [False, True]


def test_a_refused_input_does_not_use_the_approval() -> None:
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    backend = FakeBackend()
    with pytest.raises(InvalidInputError):
        MotionAgent(backend).execute(approved, {"red block": (0.4, 0.0, 0.025)})  # type: ignore[arg-type]
    assert backend.motions() == []
    assert MotionAgent(backend).execute(approved, pick_scene()).success
    with pytest.raises(ApprovalError, match="already used"):
        MotionAgent(backend).execute(approved, pick_scene())


def test_an_approved_recovery_runs_once(tmp_path) -> None:  # type: ignore[no-untyped-def]
    log = AuditLog(tmp_path / "audit.jsonl")
    backend = FakeBackend()
    here = tuple(backend.position)
    recovery = propose_recovery(here, here, from_digest="a" * 64, reason="a test halt")
    approved = approve_recovery(recovery, lambda r: Decision.approve("ann"))
    assert MotionAgent(backend, audit=log).recover(approved).success
    moved = len(backend.motions())
    backend.position = np.array(here, dtype=float)  # back where the recovery starts
    for agent in (MotionAgent(backend, audit=log), MotionAgent(FakeBackend())):
        with pytest.raises(ApprovalError, match=r"already used.*[Aa]pprove the recovery again"):
            agent.recover(approved)
    assert len(backend.motions()) == moved
    events = _events(tmp_path / "audit.jsonl")
    assert events.count("recovery_started") == 1 and events.count("recovery_refused") == 1
    assert approved.used


@pytest.mark.parametrize(
    ("request_text", "reader"),
    [
        ("set approach height to 12 cm", "rules"),  # the operation sets 19 cm
        ("set approach height to 19 cm", "llm:gpt-5-mini"),  # the rules read it
        ("make it gentler on the approach", "rules"),  # only a model reads that
    ],
)
def test_a_sealed_plan_whose_history_lies_moves_nothing(request_text: str, reader: str) -> None:
    from hammr.approval.seal import _issue

    edited = PLANNER.edit(PLANNER.plan(LIFT), "set approach height to 19 cm")
    data = json.loads(edited.model_dump_json())
    data["history"][0].update(request=request_text, interpreted_by=reader)
    data["digest"] = ""
    forged = Plan.model_validate(data)
    backend = FakeBackend()
    # a seal made without the gate's derive (the gate refuses this plan outright)
    with pytest.raises(ApprovalError, match="edit v2"):
        request_approval(forged, always_approve)
    approved = _issue(forged, None, "ann")
    with pytest.raises(ApprovalError, match="edit v2"):
        MotionAgent(backend).execute(approved, pick_scene())
    assert backend.calls == [] and backend.motions() == []


# ================================================================= faulty backends
class Faulty(FakeBackend):
    def __init__(self, fault: str, at: int = 2) -> None:
        super().__init__()
        self.fault, self.at = fault, at

    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        result = super().move_to_position(position, **kw)
        if self.moves != self.at:
            return result
        if self.fault == "raise":
            raise RuntimeError("controller lost")
        if self.fault == "timeout":
            raise TimeoutError("no reply in 5 s")
        if self.fault == "none":
            return None
        if self.fault == "nan":
            return MoveResult(True, np.array([np.nan, 0.0, 0.2]), 0.0, 1, 0.1)
        if self.fault == "ctrl-c":
            raise KeyboardInterrupt
        raise AssertionError(self.fault)


@pytest.mark.parametrize(
    ("fault", "said"),
    [
        ("raise", "RuntimeError: controller lost"),
        ("timeout", "TimeoutError"),
        ("none", "returned NoneType"),
        ("nan", "reported the tool at"),
    ],
)
def test_a_faulty_backend_halts_stops_and_is_recorded(fault: str, said: str, tmp_path) -> None:
    backend = Faulty(fault)
    log = AuditLog(tmp_path / "audit.jsonl")
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend, audit=log).execute(approved, pick_scene())
    assert not result.success and result.halted_by == "fault" and said in (result.error or "")
    assert backend.stopped.is_set()
    assert backend.moves == 2  # nothing moved after the fault
    last = json.loads(log.path.read_text().splitlines()[-1])
    assert last["event"] == "execution_halted" and last["data"]["cause"] == "fault"


def test_ctrl_c_during_a_move_stops_the_arm() -> None:
    backend = Faulty("ctrl-c")
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend).execute(approved, pick_scene())
    assert result.interrupted and not result.success and backend.stopped.is_set()
    assert backend.moves == 2


def test_ctrl_c_during_a_move_keeps_the_robot_time_it_ran() -> None:
    backend = Faulty("ctrl-c")  # the second move runs 0.5 s on the robot's clock, then Ctrl-C
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend).execute(approved, pick_scene())
    assert result.interrupted
    assert result.outcomes[-1].sim_time == pytest.approx(0.5)  # measured on the robot's clock
    assert result.sim_time == pytest.approx(backend.time)  # every robot second is counted


def test_a_cancel_token_stops_before_the_next_action() -> None:
    cancel = threading.Event()
    backend = FakeBackend()

    def after(action) -> None:  # type: ignore[no-untyped-def]
        cancel.set()

    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend, after_action=after).execute(approved, pick_scene(), cancel=cancel)
    assert result.interrupted and len(backend.motions()) == 1 and backend.stopped.is_set()


# ====================================================================== grounded
def _grounded(agent: MotionAgent, scene: SceneEstimate, plan: Plan | None = None):  # type: ignore[no-untyped-def]
    plan = plan or PLANNER.plan(LIFT)
    return request_approval(plan, always_approve, ground=lambda p: agent.ground(p, scene))


def test_grounding_moves_nothing_and_executes_exactly_what_was_shown() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend, speed=0.25)
    approved = _grounded(agent, pick_scene())
    assert backend.motions() == []
    shown = approved.grounded
    assert shown is not None and shown.plan_digest == approved.digest
    assert {o.key for o in shown.objects} == {"red cube#1", "lift target#1"}
    result = agent.execute(approved, pick_scene())
    assert result.success
    moves = [c[1][0] for c in backend.calls if c[0] == "move"]
    goals = [s.tool_goal for s in shown.steps if s.tool_goal is not None]
    assert moves[-1] == pytest.approx(goals[-1], abs=1e-4)
    assert {s.speed for s in shown.steps if s.speed is not None} <= {0.25, 0.15}


def test_a_scene_that_moved_after_approval_is_refused() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    approved = _grounded(agent, pick_scene())
    moved = SceneEstimate({"red cube": (cube("red cube", (0.55, -0.1)),), "lift target": (zone(),)})
    result = agent.execute(approved, moved)
    assert not result.success and result.halted_by == "off_plan"
    assert "moved 5.0 cm" in (result.error or "")
    assert backend.motions() == []


def test_a_relook_outside_the_tolerance_halts_the_stack() -> None:
    from test_motion_agent import _stack_scene

    first = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)])

    def relocate(plan, scene):  # type: ignore[no-untyped-def]
        remaining = scene.instances("green cube")[1:]
        far = cube("green cube", (remaining[0].position[0] + 0.05, remaining[0].position[1]))
        return _stack_scene((far, *remaining[1:]))

    backend = FakeBackend()
    agent = MotionAgent(backend, relocate=relocate)
    plan = PLANNER.plan("stack 2 green blocks")
    approved = request_approval(
        plan, always_approve, ground=lambda p: agent.ground(p, _stack_scene(first))
    )
    result = agent.execute(approved, _stack_scene(first))
    assert not result.success and result.halted_by == "off_plan"
    assert result.failed_step is not None and result.failed_step > 6


def test_a_relook_that_orders_the_blocks_differently_still_stacks() -> None:
    from test_motion_agent import _stack_scene

    first = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)])

    plan = PLANNER.plan("stack 3 green blocks")
    grasp_z = 0.05 - plan.parameters["grasp_offset"].value
    backend = FakeBackend()

    def grasped() -> list[tuple[float, ...]]:
        moves = [c[1][0] for c in backend.calls if c[0] == "move"]
        return [m[:2] for m in moves if m[2] == pytest.approx(grasp_z)]

    def relocate(plan, scene):  # type: ignore[no-untyped-def]
        taken = grasped()
        left = [b for b in first if not any(np.allclose(b.position[:2], t) for t in taken)]
        return _stack_scene(tuple(reversed(left)))  # the blocks not stacked, in another order

    agent = MotionAgent(backend, relocate=relocate)
    approved = request_approval(
        plan, always_approve, ground=lambda p: agent.ground(p, _stack_scene(first))
    )
    result = agent.execute(approved, _stack_scene(first))
    assert result.success, result.error
    assert grasped() == [pytest.approx(b.position[:2]) for b in first]  # the approved order
