"""The drive, the motion agent's one way to the robot: a cancel token stops a move while it is
still running, nothing moves without a live seal for the step being executed, and where a move
ends at rest its arrival is measured, not believed."""

from __future__ import annotations

import json
import threading
from dataclasses import replace

import numpy as np
import pytest
from fake_backend import FakeBackend
from test_motion_agent import cube, pick_scene, push_button

from hammr.agents import MotionAgent, SceneEstimate
from hammr.agents.motion.state import _Run
from hammr.approval import (
    Decision,
    always_approve,
    approve_recovery,
    propose_recovery,
    request_approval,
)
from hammr.audit import AuditLog
from hammr.backend import GripperResult, MoveResult
from hammr.errors import ApprovalError
from hammr.plan import Primitive
from hammr.planner import Planner

PLANNER = Planner()
LIFT = "pick up the red block and lift it up to the target"
SAFETY = 10.0
"""Seconds a hung call waits for stop() before it gives up as a driver would (so that a test
can fail, never hang)."""


class Flag:
    """A cancel token with ``is_set()`` only (no ``wait()``)."""

    def __init__(self) -> None:
        self._set = False

    def set(self) -> None:
        self._set = True

    def is_set(self) -> bool:
        return self._set


class Hanging(FakeBackend):
    """The ``hang_at``-th move (1-based) hangs in the driver until ``stop()`` is called, then
    returns as ``report`` says: ``"stopped"`` (as the protocol asks) or ``"success"`` (a driver
    that finished the move anyway and says nothing of the stop)."""

    def __init__(self, hang_at: int = 2, *, report: str = "stopped") -> None:
        super().__init__()
        self.hang_at, self.report = hang_at, report
        self.hung = threading.Event()
        self.stopped_in_flight = False

    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        if self.moves + 1 != self.hang_at:
            return super().move_to_position(position, **kw)
        self.moves += 1
        self.calls.append(("move", (tuple(np.round(np.asarray(position), 4)), kw.get("yaw"))))
        self.hung.set()
        self.stopped_in_flight = self.stopped.wait(SAFETY)
        if not self.stopped_in_flight:
            return MoveResult(False, self.position.copy(), 0.1, 1, SAFETY, "the driver gave up")
        if self.report == "success":
            self.position = np.asarray(position, dtype=float).copy()
            return MoveResult(True, self.position.copy(), 0.0, 10, 0.5)
        return MoveResult(False, self.position.copy(), 0.05, 5, 0.2, "stopped", stopped=True)


class HangingGripper(FakeBackend):
    """Every gripper action hangs until ``stop()`` is called."""

    def __init__(self) -> None:
        super().__init__()
        self.hung = threading.Event()
        self.stopped_in_flight = False

    def control_gripper(self, action: str) -> GripperResult:
        self.calls.append(("gripper", action))
        self.hung.set()
        self.stopped_in_flight = self.stopped.wait(SAFETY)
        return GripperResult(action, 0.04, False, 1, 0.1)  # type: ignore[arg-type]


def _cancel_when_hung(hung: threading.Event, token: threading.Event | Flag) -> threading.Thread:
    def go() -> None:
        if hung.wait(SAFETY):
            token.set()

    thread = threading.Thread(target=go, daemon=True)
    thread.start()
    return thread


# ======================================================== a cancel token stops a move in flight
@pytest.mark.parametrize("token_kind", [threading.Event, Flag])
@pytest.mark.parametrize("report", ["stopped", "success"])
def test_a_cancel_token_stops_a_move_that_hangs_in_the_driver(token_kind, report) -> None:  # type: ignore[no-untyped-def]
    backend = Hanging(hang_at=2, report=report)
    token = token_kind()
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    setter = _cancel_when_hung(backend.hung, token)
    result = MotionAgent(backend).execute(approved, pick_scene(), cancel=token)
    setter.join(SAFETY)
    assert backend.stopped_in_flight, "stop() was not called while the move was running"
    assert result.halted_by == "interrupted" and result.interrupted and not result.success
    assert backend.moves == 2  # nothing moved after the cancelled move


def test_a_cancel_token_stops_a_gripper_action_that_hangs() -> None:
    backend = HangingGripper()
    token = threading.Event()
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    setter = _cancel_when_hung(backend.hung, token)
    result = MotionAgent(backend).execute(approved, pick_scene(), cancel=token)
    setter.join(SAFETY)
    assert backend.stopped_in_flight and result.halted_by == "interrupted"
    assert [c for c in backend.motions() if c[0] == "gripper"] == [("gripper", "open")]


@pytest.mark.parametrize(("report", "robot_s"), [("stopped", 0.2), ("success", 0.5)])
def test_a_stopped_move_keeps_its_robot_time(report: str, robot_s: float) -> None:
    backend = Hanging(hang_at=2, report=report)
    token = threading.Event()
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    setter = _cancel_when_hung(backend.hung, token)
    result = MotionAgent(backend).execute(approved, pick_scene(), cancel=token)
    setter.join(SAFETY)
    cut = result.outcomes[-1]
    assert result.interrupted and not cut.success
    assert cut.sim_time == pytest.approx(robot_s)  # what the stopped move's result said
    assert result.sim_time == pytest.approx(sum(o.sim_time for o in result.outcomes))
    # every action before (the fake's clock: the hung move adds nothing to it), then the cut one
    assert result.sim_time == pytest.approx(backend.time + robot_s)


def test_a_stopped_gripper_action_keeps_its_robot_time() -> None:
    backend = HangingGripper()
    token = threading.Event()
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    setter = _cancel_when_hung(backend.hung, token)
    result = MotionAgent(backend).execute(approved, pick_scene(), cancel=token)
    setter.join(SAFETY)
    assert result.interrupted and result.outcomes[-1].sim_time == pytest.approx(0.1)


def _approved_recovery(backend: FakeBackend):  # type: ignore[no-untyped-def]
    recovery = propose_recovery(
        tuple(backend.position), (0.3, 0.0, 0.3), from_digest="a" * 64, reason="a test halt"
    )
    return approve_recovery(recovery, lambda r: Decision.approve("ann"))


@pytest.mark.parametrize("token_kind", [threading.Event, Flag])
def test_a_cancel_token_stops_a_recovery_move_that_hangs(token_kind) -> None:  # type: ignore[no-untyped-def]
    backend = Hanging(hang_at=1)
    token = token_kind()
    approved = _approved_recovery(backend)
    setter = _cancel_when_hung(backend.hung, token)
    result = MotionAgent(backend).recover(approved, cancel=token)
    setter.join(SAFETY)
    assert backend.stopped_in_flight and result.halted_by == "interrupted"
    assert backend.moves == 1 and backend.motions()[-1][0] == "move"  # the gripper stayed shut


# ============================================== private paths move nothing without a live seal
def _private_calls(agent: MotionAgent, run: _Run):  # type: ignore[no-untyped-def]
    steps = {s.primitive: s for s in reversed(run.plan.steps)}
    point = np.array([0.5, -0.1, 0.2])
    return {
        "_step": lambda: agent._step(run, run.plan.steps[0]),
        "_step (gripper)": lambda: agent._step(run, steps[Primitive.CLOSE_GRIPPER]),
        "_move": lambda: agent._move(run, steps[Primitive.APPROACH_ABOVE], [point], None),
        "_gripper": lambda: agent._gripper(run, steps[Primitive.OPEN_GRIPPER]),
        "_transport": lambda: agent._transport(run, steps[Primitive.TRANSPORT_TO], point, None),
    }


@pytest.mark.parametrize("name", ["_step", "_step (gripper)", "_move", "_gripper", "_transport"])
def test_private_motion_helpers_refuse_a_plan_nobody_approved(name: str) -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    run = _Run(plan=PLANNER.plan(LIFT), scene=pick_scene())  # built by hand: no approval
    with pytest.raises(ApprovalError):
        _private_calls(agent, run)[name]()
    assert backend.motions() == []


def _spied(agent: MotionAgent, seen: list[tuple[_Run, object]]):  # type: ignore[no-untyped-def]
    original = agent._step

    def spy(run, step):  # type: ignore[no-untyped-def]
        seen.append((run, step))
        return original(run, step)

    agent._step = spy  # type: ignore[method-assign]
    return original


@pytest.mark.parametrize("name", ["_step", "_step (gripper)", "_move", "_gripper", "_transport"])
def test_an_executions_run_moves_nothing_once_it_has_ended(name: str) -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    seen: list[tuple[_Run, object]] = []
    original = _spied(agent, seen)
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    assert agent.execute(approved, pick_scene()).success
    run, step = seen[-1]
    moved = len(backend.motions())
    agent._step = original  # type: ignore[method-assign]
    with pytest.raises(ApprovalError):
        agent._step(run, step)  # type: ignore[arg-type]
    with pytest.raises(ApprovalError):
        _private_calls(agent, run)[name]()
    assert len(backend.motions()) == moved


def test_during_an_execution_only_the_step_being_executed_moves() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    refused: list[str] = []
    seen: list[tuple[_Run, object]] = []
    original = agent._step

    def meddle(run, step):  # type: ignore[no-untyped-def]
        seen.append((run, step))
        if step.index == 2:  # another step of the same live execution, out of turn
            later = run.plan.steps[5]
            before = len(backend.motions())
            try:
                original(run, later)
            except ApprovalError as exc:
                refused.append(str(exc))
            assert len(backend.motions()) == before
        return original(run, step)

    agent._step = meddle  # type: ignore[method-assign]
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = agent.execute(approved, pick_scene())
    assert result.success and len(refused) == 1


def test_a_run_with_an_unapproved_plan_swapped_in_moves_nothing() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    other = PLANNER.plan("reach the red target")
    refused: list[str] = []
    original = agent._step

    def swap(run, step):  # type: ignore[no-untyped-def]
        if step.index == 2:
            run.plan = other  # the live run now carries a plan nobody approved
        return original(run, step)

    agent._step = swap  # type: ignore[method-assign]
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = agent.execute(approved, pick_scene())
    refused.append(result.halted_by or "")
    assert result.halted_by == "approval" and len(backend.motions()) == 1


def test_another_thread_cannot_move_the_step_being_executed() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    refused: list[BaseException] = []
    original = agent._step

    def meddle(run, step):  # type: ignore[no-untyped-def]
        if step.primitive is Primitive.APPROACH_ABOVE:
            point = np.array([0.5, -0.1, 0.3])

            def elsewhere() -> None:
                try:
                    agent._move(run, step, [point], None)
                except ApprovalError as exc:
                    refused.append(exc)

            before = len(backend.motions())
            other = threading.Thread(target=elsewhere)
            other.start()
            other.join(SAFETY)
            assert len(backend.motions()) == before
        return original(run, step)

    agent._step = meddle  # type: ignore[method-assign]
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    assert agent.execute(approved, pick_scene()).success
    assert len(refused) == 1 and "another thread" in str(refused[0])


# ============================================================= arrival is measured, not believed
class Lying(FakeBackend):
    """The ``at``-th move (1-based) reports arrival (``error`` 0) while the tool stands
    ``off`` (base frame, m) from the goal; ``claim`` says where it reports the tool: at the goal
    (``"goal"``) or where it really is (``"truth"``)."""

    def __init__(self, at: int = 2, off=(0.0, 0.0, 0.1), claim: str = "goal") -> None:  # type: ignore[no-untyped-def]
        super().__init__()
        self.at, self.off, self.claim = at, np.asarray(off, dtype=float), claim

    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        result = super().move_to_position(position, **kw)
        if self.moves != self.at:
            return result
        goal = self.position.copy()
        self.position = goal + self.off
        reported = goal if self.claim == "goal" else self.position.copy()
        return MoveResult(True, reported, 0.0, 10, 0.5)


@pytest.mark.parametrize("claim", ["goal", "truth"])
@pytest.mark.parametrize("off", [(0.0, 0.0, 0.1), (0.006, 0.0, 0.0)])
def test_a_move_that_says_it_arrived_but_did_not_is_a_fault(claim, off, tmp_path) -> None:  # type: ignore[no-untyped-def]
    backend = Lying(at=2, off=off, claim=claim)
    log = AuditLog(tmp_path / "audit.jsonl")
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend, audit=log).execute(approved, pick_scene())
    assert not result.success and result.halted_by == "fault"
    assert result.failed_step is not None and backend.stopped.is_set()
    assert backend.moves == 2  # nothing moved after it
    last = json.loads(log.path.read_text().splitlines()[-1])
    assert last["event"] == "execution_halted" and last["data"]["cause"] == "fault"


def test_a_move_within_the_tolerance_reports_the_measured_distance() -> None:
    backend = Lying(at=1, off=(0.003, 0.0, 0.0), claim="goal")  # within its 5 mm
    approved = request_approval(PLANNER.plan("reach the red target"), always_approve)
    scene = SceneEstimate({"red sphere": (cube("red sphere", (0.5, 0.1)),)})
    result = MotionAgent(backend).execute(approved, scene)
    assert result.success, result.error
    first = result.outcomes[0]
    assert "3.0 mm from the goal" in first.detail
    (goal, _), *_ = [c[1] for c in backend.calls if c[0] == "move"]
    assert first.reached == pytest.approx(np.add(goal, (0.003, 0.0, 0.0)))


def test_a_recovery_move_that_did_not_arrive_is_a_fault() -> None:
    backend = Lying(at=1)
    result = MotionAgent(backend).recover(_approved_recovery(backend))
    assert not result.success and result.halted_by == "fault" and backend.stopped.is_set()
    assert backend.moves == 1


class BlockedPress(FakeBackend):
    """The press (the second move) is stopped by the button ``depth`` m beyond first contact;
    it reports the tool ``claim`` m deeper than it stands (0: the truth)."""

    def __init__(self, depth: float, claim: float = 0.0) -> None:
        super().__init__()
        self.depth, self.claim = depth, claim

    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        if self.moves + 1 != 2:
            return super().move_to_position(position, **kw)
        target = np.asarray(position, dtype=float)
        self.moves += 1
        self.calls.append(("move", (tuple(np.round(target, 4)), kw.get("yaw"))))
        touch = 0.048 + self.gripper.tip_offset  # the tool where the fingertips meet the top
        self.position = np.array([target[0], target[1], touch - self.depth])
        reported = self.position - [0.0, 0.0, self.claim]
        error = float(np.linalg.norm(reported - target))
        return MoveResult(False, reported, error, 5, 0.2, "blocked", blocked=True)


def test_a_blocked_press_that_got_far_enough_still_succeeds() -> None:
    backend = BlockedPress(depth=0.008)
    approved = request_approval(PLANNER.plan("push the button"), always_approve)
    result = MotionAgent(backend).execute(approved, SceneEstimate({"button": (push_button(),)}))
    assert result.success, result.error
    assert "8.0 mm beyond first contact" in result.outcomes[2].detail


def test_a_blocked_press_is_judged_by_where_the_tool_is_measured() -> None:
    backend = BlockedPress(depth=0.0, claim=0.02)  # says 2 cm deep, stands on the top
    approved = request_approval(PLANNER.plan("push the button"), always_approve)
    result = MotionAgent(backend).execute(approved, SceneEstimate({"button": (push_button(),)}))
    assert not result.success and result.halted_by == "fault", result.error
    assert backend.stopped.is_set() and backend.moves == 2


def test_a_backends_wide_tolerance_does_not_widen_the_approved_one() -> None:
    from hammr.backend import Capabilities

    class Coarse(Lying):
        @property
        def capabilities(self) -> Capabilities:
            return Capabilities(position_tolerance=0.02)  # it calls 2 cm "arrived"

    backend = Coarse(at=2, off=(0.015, 0.0, 0.0), claim="truth")
    agent = MotionAgent(backend)
    approved = request_approval(
        PLANNER.plan(LIFT),
        always_approve,
        ground=lambda p: agent.ground(p, pick_scene(), tolerance=0.01),
    )
    assert approved.grounded is not None and approved.grounded.tolerance < 0.015
    result = agent.execute(approved, pick_scene())
    assert not result.success and result.halted_by == "fault" and backend.moves == 2


# ============================================ a gripper's answer is held to its measured state
class GripperLiar(FakeBackend):
    """The close (or open) reports ``said`` (opening m, holding); the fingers do as the fake
    does, so ``get_state()`` measures what really happened."""

    def __init__(self, action: str, said: tuple[float, bool], *, closes: bool = True) -> None:
        super().__init__()
        self.action, self.said, self.closes = action, said, closes

    def control_gripper(self, action: str) -> GripperResult:
        if action == "close" and not self.closes:
            self.calls.append(("gripper", action))  # never closes
            result = GripperResult("close", self._opening(), self._holding(), 10, 0.2)
        else:
            result = super().control_gripper(action)
        if action != self.action:
            return result
        opening, holding = self.said
        return GripperResult(result.action, opening, holding, 10, 0.2)


@pytest.mark.parametrize(
    ("action", "said", "closes"),
    [
        ("close", (0.0, True), False),  # says it holds; it never closed
        ("close", (0.05, True), False),  # the gap of a held cube, never closed
        ("close", (0.05, False), True),  # says nothing is held; the cube is held
        ("close", (0.03, True), True),  # holds, but the gap it gives is 2 cm off the measured
        ("open", (0.08, True), True),  # says it still holds after opening
        ("open", (0.02, False), True),  # says 2 cm open; measured fully open
    ],
)
def test_a_gripper_result_the_measured_state_contradicts_is_a_fault(
    action: str, said: tuple[float, bool], closes: bool, tmp_path
) -> None:
    backend = GripperLiar(action, said, closes=closes)
    log = AuditLog(tmp_path / "audit.jsonl")
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend, audit=log).execute(approved, pick_scene())
    assert not result.success and result.halted_by == "fault", result.error
    assert "measures" in (result.error or "") and backend.stopped.is_set()
    failed = result.outcomes[-1]
    assert failed.primitive in (Primitive.OPEN_GRIPPER, Primitive.CLOSE_GRIPPER)
    assert backend.motions()[-1] == ("gripper", action)  # nothing moved after it
    last = json.loads(log.path.read_text().splitlines()[-1])
    assert last["event"] == "execution_halted" and last["data"]["cause"] == "fault"


def test_a_gripper_gap_measured_a_little_differently_is_accepted() -> None:
    backend = GripperLiar("close", (0.0515, True))  # the state says 5.0 cm: 1.5 mm apart
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend).execute(approved, pick_scene())
    assert result.success, result.error
    assert any("object held" in o.detail for o in result.outcomes)


def test_a_gripper_result_of_another_action_is_a_fault() -> None:
    class Backwards(FakeBackend):
        def control_gripper(self, action: str) -> GripperResult:
            result = super().control_gripper(action)
            return GripperResult("open", result.opening, result.holding, 10, 0.2)

    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(Backwards()).execute(approved, pick_scene())
    assert result.halted_by == "fault" and "'open'" in (result.error or "")


# ============================================ a commanded yaw is measured on arrival
class YawIgnored(FakeBackend):
    """Moves arrive in position; the wrist takes ``yaw + turn`` of each yaw commanded."""

    def __init__(self, turn: float, **kw) -> None:  # type: ignore[no-untyped-def]
        super().__init__(**kw)
        self.turn = turn

    def move_to_position(self, position, *, yaw=None, **kw):  # type: ignore[no-untyped-def]
        before = self.yaw
        result = super().move_to_position(position, yaw=yaw, **kw)
        if yaw is not None:
            self.yaw = before if self.turn is None else float(yaw) + self.turn
        return result


@pytest.mark.parametrize("turn", [None, 0.6, -0.3, np.pi / 2])
def test_a_move_whose_measured_yaw_is_off_the_commanded_one_is_a_fault(turn, tmp_path) -> None:  # type: ignore[no-untyped-def]
    backend = YawIgnored(turn, wrist_yaw=0.6)  # None: the wrist keeps the yaw it had
    log = AuditLog(tmp_path / "audit.jsonl")
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend, audit=log).execute(approved, pick_scene())
    assert not result.success and result.halted_by == "fault", result.error
    assert "yaw" in (result.error or "") and backend.stopped.is_set()
    assert backend.moves == 1  # the first move with a yaw halts the plan
    last = json.loads(log.path.read_text().splitlines()[-1])
    assert last["event"] == "execution_halted" and last["data"]["cause"] == "fault"


@pytest.mark.parametrize("turn", [np.pi, -np.pi, 0.01])
def test_a_yaw_turned_by_pi_or_a_hair_off_is_the_yaw_commanded(turn: float) -> None:
    backend = YawIgnored(turn, wrist_yaw=0.6)  # a two-finger gripper is symmetric
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend).execute(approved, pick_scene())
    assert result.success, result.error


@pytest.mark.parametrize(
    "field", [{"stopped": "no"}, {"success": "yes"}, {"blocked": 1}, {"holding": "yes"}]
)
def test_a_result_flag_that_is_no_bool_is_a_fault(field: dict[str, object]) -> None:
    (name, value), *_ = field.items()

    class Flags(FakeBackend):
        def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
            result = super().move_to_position(position, **kw)
            return result if name == "holding" else replace(result, **field)

        def control_gripper(self, action: str) -> GripperResult:
            result = super().control_gripper(action)
            return replace(result, holding=value) if name == "holding" else result

    backend = Flags()
    approved = request_approval(PLANNER.plan(LIFT), always_approve)
    result = MotionAgent(backend).execute(approved, pick_scene())
    assert result.halted_by == "fault" and f"{name}={value!r}" in (result.error or "")
    assert backend.stopped.is_set()
    assert backend.moves == (0 if name == "holding" else 1)  # the first such answer halts it


class _Gap(FakeBackend):
    """Its close does ``does`` and result and state both say so (they agree on it)."""

    def __init__(self, does: str) -> None:
        super().__init__()
        self.does = does

    def _opening(self) -> float:
        if self.closed and self.does == "nothing":
            return self._gripper.max_opening  # the fingers never moved
        if self.closed and self.does == "holds open":
            return self._gripper.max_opening  # "holding" with the pads fully open
        if self.closed and self.does == "too wide":
            return 0.3
        return super()._opening()

    def _holding(self) -> bool:
        return True if self.closed and self.does == "holds open" else super()._holding()


@pytest.mark.parametrize("does", ["nothing", "holds open", "too wide"])
@pytest.mark.parametrize("command", ["push the button", LIFT])
def test_a_gripper_whose_measured_state_cannot_be_is_a_fault(does: str, command: str) -> None:
    backend = _Gap(does)
    scene = SceneEstimate({"button": (push_button(),)}) if command != LIFT else pick_scene()
    approved = request_approval(PLANNER.plan(command), always_approve)
    result = MotionAgent(backend).execute(approved, scene)
    assert result.halted_by == "fault" and "measures its gripper" in (result.error or "")
    assert backend.motions()[-1] == ("gripper", "close") and backend.stopped.is_set()
