"""An approval is used exactly once: every change of a plan's status (awaiting approval,
approved, executing, executed, rejected) is claimed in one atomic step, so two requests racing
on one plan end with at most one execution and a clear refusal for the other."""

from __future__ import annotations

import json
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from test_operator import ScriptedRobot

from hammr.approval import Decision
from hammr.audit import AuditLog, verify
from hammr.errors import ApprovalError
from hammr.operator import Operator, PlanStateError
from hammr.operator.channel import OperatorChannel, ask

COMMAND = "reach the red target"

WAIT = 60.0
"""Seconds a test waits at most for an event (generous: the machine is shared)."""


class HeldRobot(ScriptedRobot):
    """A robot whose every execution waits at its first look until the test releases it, so
    that an execution is still running when the request racing it arrives."""

    def __init__(self) -> None:
        super().__init__()
        self.release = threading.Event()

    def get_camera_observation(self, camera: str) -> Any:
        self.release.wait(WAIT)
        return super().get_camera_observation(camera)


def callback(plan: object) -> Decision:
    """The operator's approval callback: it approves every plan it is shown."""
    return Decision.approve("callback operator")


def executions(tmp_path: Path) -> int:
    """How many executions the operator core started (its ``execute`` audit records)."""
    lines = (tmp_path / "audit.jsonl").read_text().splitlines()
    return sum(json.loads(line)["event"] == "execute" for line in lines)


def race(robot: HeldRobot, *calls: Callable[[], object]) -> list[tuple[str, object]]:
    """Run ``calls`` at once (lined up by a barrier); once one of them has ended, release the
    robot so that the executions among them end too. Each outcome is ``("ok", value)`` or
    ``("refused", error)``."""
    barrier = threading.Barrier(len(calls))
    outcomes: list[tuple[str, object]] = [("pending", None)] * len(calls)
    ended = threading.Semaphore(0)

    def go(i: int, call: Callable[[], object]) -> None:
        try:
            barrier.wait(WAIT)
            outcomes[i] = ("ok", call())
        except Exception as exc:
            outcomes[i] = ("refused", exc)
        finally:
            ended.release()

    threads = [threading.Thread(target=go, args=(i, c)) for i, c in enumerate(calls)]
    switching = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # threads take turns as often as they can: every window shows
    try:
        for thread in threads:
            thread.start()
        ended.acquire(timeout=WAIT)  # a refusal comes at once; an execution waits for the robot
    finally:
        sys.setswitchinterval(switching)
    robot.release.set()
    for thread in threads:
        thread.join(WAIT)
    assert not any(thread.is_alive() for thread in threads)
    return outcomes


def one_refused(outcomes: list[tuple[str, object]]) -> ApprovalError:
    """The one refusal among two outcomes (the other must have succeeded)."""
    kinds = sorted(kind for kind, _ in outcomes)
    assert kinds == ["ok", "refused"], outcomes
    refusal = next(value for kind, value in outcomes if kind == "refused")
    assert isinstance(refusal, ApprovalError), refusal
    return refusal


@pytest.fixture
def robot() -> HeldRobot:
    return HeldRobot()


def make(robot: HeldRobot, tmp_path: Path, **kwargs: Any) -> Operator:
    return Operator(robot, audit=AuditLog(tmp_path / "audit.jsonl"), **kwargs)


def test_two_approvals_of_one_plan_at_once_one_is_refused(robot, tmp_path):
    op = make(robot, tmp_path)
    for _ in range(5):  # the same plan, proposed anew after each execution
        digest = op.propose("client", COMMAND).plan.digest
        refusal = one_refused(
            race(
                robot,
                lambda d=digest: op.approve(d, "alice"),
                lambda d=digest: op.approve(d, "bob"),
            )
        )
        assert isinstance(refusal, PlanStateError) and "already approved" in str(refusal)
        assert op.plans.get(digest).status == "approved"
        robot.release.set()
        op.execute("client", digest)  # nothing to see in the scripted images: it ends there
        with pytest.raises(ApprovalError, match="awaiting the operator's approval"):
            op.execute("client", digest)  # the one approval was used
    assert executions(tmp_path) == 5
    op.close()
    assert verify(tmp_path / "audit.jsonl").ok


@pytest.mark.parametrize("second", ["approve", "execute", "reject"])
def test_an_approved_plan_executes_once_whatever_races_its_execution(robot, tmp_path, second):
    op = make(robot, tmp_path)
    digest = op.propose("client", COMMAND).plan.digest
    op.approve(digest, "alice")
    other = {
        "approve": lambda: op.approve(digest, "bob"),
        "execute": lambda: op.execute("client", digest),
        "reject": lambda: op.reject(digest, "changed my mind", "bob"),
    }[second]
    refusal = one_refused(race(robot, lambda: op.execute("client", digest), other))
    assert isinstance(refusal, PlanStateError)
    assert executions(tmp_path) == 1
    assert op.plans.get(digest).status == "awaiting_approval"  # it ran and saw nothing
    with pytest.raises(ApprovalError, match="awaiting the operator's approval"):
        op.execute("client", digest)
    op.close()


def test_a_decision_is_taken_once_an_approval_and_a_rejection_race(robot, tmp_path):
    op = make(robot, tmp_path)
    for _ in range(5):
        digest = op.propose("client", COMMAND).plan.digest
        outcomes = race(
            robot,
            lambda d=digest: op.approve(d, "alice"),
            lambda d=digest: op.reject(d, "not that one", "bob"),
        )
        one_refused(outcomes)
        approved = outcomes[0][0] == "ok"
        assert op.plans.get(digest).status == ("approved" if approved else "rejected")
        robot.release.set()
        if approved:
            op.execute("client", digest)
        else:
            with pytest.raises(ApprovalError, match="rejected"):
                op.execute("client", digest)
    assert executions(tmp_path) == sum(
        json.loads(line)["data"].get("kind") == "approve"
        for line in (tmp_path / "audit.jsonl").read_text().splitlines()
        if json.loads(line)["event"] == "decision"
    )
    op.close()


@pytest.mark.parametrize("second", ["execute", "reject"])
def test_the_callbacks_approval_is_used_once(robot, tmp_path, second):
    op = make(robot, tmp_path, approver=callback)
    for round in range(1, 6):  # the same plan, proposed anew after each execution
        robot.release.clear()
        digest = op.propose("client", COMMAND).plan.digest
        other = {
            "execute": lambda d=digest: op.execute("client", d),
            "reject": lambda d=digest: op.reject(d, "not now", "bob"),
        }[second]
        one_refused(race(robot, lambda d=digest: op.execute("client", d), other))
        assert executions(tmp_path) <= round
        if second == "execute":
            assert executions(tmp_path) == round
    op.close()


def test_an_ungated_core_runs_one_plan_once_at_a_time(robot, tmp_path):
    op = make(robot, tmp_path, gated=False)
    digest = op.propose("client", COMMAND).plan.digest
    refusal = one_refused(
        race(robot, lambda: op.execute("client", digest), lambda: op.execute("client", digest))
    )
    assert isinstance(refusal, PlanStateError) and "executing" in str(refusal)
    assert executions(tmp_path) == 1
    op.close()


def test_a_decision_is_not_taken_twice_in_a_row(robot, tmp_path):
    robot.release.set()
    op = make(robot, tmp_path)
    digest = op.propose("client", COMMAND).plan.digest
    op.approve(digest, "alice")
    with pytest.raises(PlanStateError, match="already approved by alice"):
        op.approve(digest, "alice")
    with pytest.raises(PlanStateError, match="already approved by alice"):
        op.reject(digest, "changed my mind", "bob")
    assert op.plans.get(digest).status == "approved"
    op.execute("client", digest)  # nothing to see: it ends before motion, the approval used
    with pytest.raises(ApprovalError, match="awaiting the operator's approval"):
        op.execute("client", digest)
    op.approve(digest, "alice")  # a new decision
    op.execute("client", digest)
    assert executions(tmp_path) == 2
    op.close()


def test_a_claimed_execution_runs_once(robot, tmp_path):
    robot.release.set()
    op = make(robot, tmp_path)
    digest = op.propose("client", COMMAND).plan.digest
    op.approve(digest, "alice")
    claim = op.claim_execution("client", digest)
    assert op.plans.get(digest).status == "executing"
    with pytest.raises(PlanStateError, match="executing"):
        op.claim_execution("client", digest)
    op.execute_claimed(claim)
    with pytest.raises(PlanStateError, match="already ran"):
        op.execute_claimed(claim)
    assert executions(tmp_path) == 1
    op.close()


def test_a_faulted_execution_leaves_no_approval_to_use_again(tmp_path):
    class FaultyRobot(ScriptedRobot):
        def get_camera_observation(self, camera):
            raise RuntimeError("the camera cable came loose")

    op = Operator(FaultyRobot(), audit=AuditLog(tmp_path / "audit.jsonl"))
    digest = op.propose("client", COMMAND).plan.digest
    op.approve(digest, "alice")
    result = op.execute("client", digest)
    assert not result.executed and "cable" in str(result.error)
    assert op.plans.get(digest).status == "awaiting_approval"
    with pytest.raises(ApprovalError, match="awaiting the operator's approval"):
        op.execute("client", digest)
    op.close()


def test_the_operator_socket_refuses_a_second_approval(robot, tmp_path):
    op = make(robot, tmp_path)
    path = tmp_path / "op.sock"
    channel = OperatorChannel(op, path)
    try:
        digest = op.propose("client", COMMAND).plan.digest
        answers = race(
            robot,
            lambda: ask(path, "approve", digest, operator="alice"),
            lambda: ask(path, "approve", digest, operator="bob"),
        )
        replies = [value for _, value in answers]
        assert sorted(bool(r["ok"]) for r in replies) == [False, True], replies  # type: ignore[index]
        refused = next(r for r in replies if not r["ok"])  # type: ignore[index]
        assert "already approved" in refused["error"]  # type: ignore[index]
        assert op.plans.get(digest).status == "approved"
    finally:
        channel.close()
        op.close()


def test_a_stop_between_the_claim_and_the_run_is_not_lost(tmp_path):
    import numpy as np

    from hammr.sim import MujocoBackend

    op = Operator(MujocoBackend(), audit=AuditLog(tmp_path / "audit.jsonl"))
    op.load_task("client", "reach_target", seed=0, variation=0)
    digest = op.propose("client", "reach the red target").plan.digest
    op.approve(digest, "alice")
    claim = op.claim_execution("client", digest)
    before = op.state().tool_position
    op.stop("alice")  # pressed after the approval was taken, before the run began
    result = op.execute_claimed(claim)
    assert not result.executed and result.execution is not None
    assert result.execution.halted_by == "interrupted"
    assert np.allclose(op.state().tool_position, before, atol=1e-3)
    op.close()
