"""The approval gate (hammr.approval): decisions, the seal, built-in approvers."""

from __future__ import annotations

import copy
import io
import json
import pickle
from pathlib import Path

import pytest
from pydantic import ValidationError

from hammr.approval import (
    ALWAYS_APPROVE_NAME,
    ApprovedPlan,
    ConsoleApprover,
    Decision,
    always_approve,
    auto_approve,
    request_approval,
    require_approval,
)
from hammr.audit import AuditLog, verify
from hammr.errors import ApprovalError, InvalidInputError
from hammr.plan import Plan, RiskLevel
from hammr.planner import Planner


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner()


@pytest.fixture(scope="module")
def stack(planner: Planner) -> Plan:
    return planner.plan("stack 3 green blocks")


@pytest.fixture(scope="module")
def reach(planner: Planner) -> Plan:
    return planner.plan("reach the red target")


def approver(*decisions: Decision):  # type: ignore[no-untyped-def]
    queue = list(decisions)
    shown: list[Plan] = []

    def decide(plan: Plan) -> Decision:
        shown.append(plan)
        return queue.pop(0)

    decide.shown = shown  # type: ignore[attr-defined]
    return decide


# ======================================================================= decisions
def test_decisions() -> None:
    assert Decision.approve("ann").kind == "approve"
    assert Decision.reject("too risky", approver="ann").reason == "too risky"
    assert Decision.edit("remove step 25", approver="ann").text == "remove step 25"
    for bad in (
        {"kind": "reject", "approver": "ann"},
        {"kind": "edit", "approver": "ann", "text": "  "},
        {"kind": "approve", "approver": " "},
        {"kind": "approve", "approver": "ann", "text": "x"},
        {"kind": "maybe", "approver": "ann"},
    ):
        with pytest.raises(ValidationError):
            Decision.model_validate(bad)


# ============================================================================ gate
def test_approval_seals_the_plan(stack: Plan) -> None:
    approved = request_approval(stack, approver(Decision.approve("ann")))
    assert approved.digest == stack.digest and approved.approver == "ann"
    assert approved.approved_at.tzinfo is not None
    assert approved.plan == stack and approved.verify(stack) == stack
    assert require_approval(approved) == stack
    assert require_approval(approved, stack) == stack


def test_rejection_raises_and_nothing_is_approved(stack: Plan) -> None:
    with pytest.raises(ApprovalError, match="ann rejected the plan: too risky"):
        request_approval(stack, approver(Decision.reject("too risky", approver="ann")))


def test_edit_loop_shows_each_new_plan(planner: Planner, stack: Plan) -> None:
    decide = approver(
        Decision.edit("set grasp offset to 9 cm", approver="ann"),  # refused: out of range
        Decision.edit("set grasp offset to 2 cm", approver="ann"),
        Decision.approve("ann"),
    )
    approved = request_approval(stack, decide, planner=planner)
    shown = decide.shown  # type: ignore[attr-defined]
    assert [p.version for p in shown] == [1, 1, 2]
    assert approved.plan.version == 2 and approved.digest == shown[-1].digest
    assert approved.plan.parameters["grasp_offset"].value == pytest.approx(0.02)
    with pytest.raises(ApprovalError, match="not the approved one"):
        approved.verify(stack)


def test_edit_without_planner_fails(stack: Plan) -> None:
    with pytest.raises(ApprovalError, match="no planner"):
        request_approval(stack, approver(Decision.edit("remove step 25", approver="ann")))


def test_approver_must_return_a_decision(stack: Plan) -> None:
    with pytest.raises(ApprovalError, match="not a Decision"):
        request_approval(stack, lambda plan: True)  # type: ignore[arg-type,return-value]
    with pytest.raises(ApprovalError, match="not a Decision"):
        request_approval(stack, lambda plan: {"kind": "approve", "approver": "x"})  # type: ignore[arg-type,return-value]


def test_endless_edits_end_in_refusal(planner: Planner, stack: Plan) -> None:
    def decide(plan: Plan) -> Decision:
        return Decision.edit("set approach height to 15 cm", approver="ann")

    with pytest.raises(ApprovalError, match="after 3 rounds"):
        request_approval(stack, decide, planner=planner, max_rounds=3)


def test_gate_arguments(stack: Plan) -> None:
    with pytest.raises(ApprovalError):
        request_approval(stack.model_dump(), always_approve)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        request_approval(stack, "yes")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        request_approval(stack, always_approve, max_rounds=0)


# ============================================================ cannot be bypassed
def test_an_approved_plan_cannot_be_built_by_hand(stack: Plan) -> None:
    with pytest.raises(ApprovalError, match="only be created"):
        ApprovedPlan(stack, stack.digest, "mallory")
    with pytest.raises(TypeError, match="final"):

        class Mine(ApprovedPlan):  # type: ignore[misc]
            pass

    forged = object.__new__(ApprovedPlan)
    with pytest.raises(ApprovalError, match="not issued"):
        require_approval(forged, stack)
    with pytest.raises(ApprovalError, match="not issued"):
        forged.verify()


def test_a_plan_is_not_an_approval(stack: Plan) -> None:
    with pytest.raises(ApprovalError, match="needs an ApprovedPlan"):
        require_approval(stack)
    with pytest.raises(ApprovalError, match="needs an ApprovedPlan"):
        require_approval({"plan": stack, "digest": stack.digest})


def test_an_approval_cannot_be_copied_or_changed(stack: Plan) -> None:
    approved = request_approval(stack, always_approve)
    for attempt in (
        lambda: copy.copy(approved),
        lambda: copy.deepcopy(approved),
        lambda: pickle.dumps(approved),
    ):
        with pytest.raises(ApprovalError):
            attempt()
    with pytest.raises(ApprovalError):
        approved._digest = "0" * 64  # type: ignore[misc]
    with pytest.raises(ApprovalError):
        del approved._plan
    assert approved.verify(stack) == stack


def test_changing_a_copy_after_approval_changes_nothing_sealed(stack: Plan) -> None:
    approved = request_approval(stack, always_approve)
    handed_out = approved.plan
    object.__setattr__(handed_out, "steps", handed_out.steps[:-1])
    assert approved.plan == stack and require_approval(approved) == stack
    assert approved.plan is not approved.plan  # every read is a fresh copy
    assert stack.is_intact()


def test_forged_seal_fields_fail(stack: Plan) -> None:
    import dataclasses

    from hammr.approval import seal

    approved = request_approval(stack, always_approve)
    with pytest.raises(AttributeError):
        object.__setattr__(approved, "_approver", "someone else")
    record = seal._REGISTRY[approved]
    seal._REGISTRY[approved] = dataclasses.replace(record, approver="someone else")
    with pytest.raises(ApprovalError, match="forged or damaged"):
        approved.verify()


def test_an_approval_is_not_reusable_for_an_edited_plan(planner: Planner, stack: Plan) -> None:
    approved = request_approval(stack, always_approve)
    edited = planner.edit(stack, "remove step 25")
    with pytest.raises(ApprovalError, match="needs a new approval"):
        require_approval(approved, edited)
    altered = stack.model_copy(update={"count": 2})  # stale digest
    with pytest.raises(ApprovalError):
        require_approval(approved, altered)
    with pytest.raises(ApprovalError, match="altered"):
        request_approval(altered, always_approve)


# ====================================================================== built-ins
def test_console_approver_approves_after_an_edit(planner: Planner, stack: Plan) -> None:
    answers = io.StringIO("\nset grasp offset to 9 cm\nremove step 25\ny\n")
    out = io.StringIO()
    console = ConsoleApprover("ann", input=answers, output=out)
    approved = request_approval(stack, console, planner=planner)
    text = out.getvalue()
    assert "AWAITING APPROVAL" in text and "Edit not applied" in text and "between" in text
    assert approved.approver == "ann" and len(approved.plan.steps) == 24


@pytest.mark.parametrize(
    ("typed", "reason"),
    [
        ("n\ntoo close to the edge\n", "too close to the edge"),
        ("no\n\n", "rejected at the console"),
        ("n: not today\n", "not today"),
        ("", "input ended before a decision"),
    ],
)
def test_console_approver_rejects(stack: Plan, typed: str, reason: str) -> None:
    console = ConsoleApprover("ann", input=io.StringIO(typed), output=io.StringIO())
    decision = console(stack)
    assert decision.kind == "reject" and decision.reason == reason


def test_console_approver_asks_again_for_an_answer_no_decision_can_hold(stack: Plan) -> None:
    typed = "lower \x1b[2J the approach\n" + "lower " * 500 + "\nn\nbad\x07\nno: too close\n"
    out = io.StringIO()
    decision = ConsoleApprover("ann", input=io.StringIO(typed), output=out)(stack)
    assert decision == Decision.reject("too close", "ann")
    assert out.getvalue().count("That answer cannot be used") == 3


def test_auto_approve_only_up_to_its_limit(reach: Plan, stack: Plan) -> None:
    auto = auto_approve()
    assert request_approval(reach, auto).approver == "auto_approve(max_risk=LOW)"
    with pytest.raises(ApprovalError, match="above the automatic limit"):
        request_approval(stack, auto)
    person = approver(Decision.approve("ann"))
    assert request_approval(stack, auto_approve(person=person)).approver == "ann"
    lift = Planner().plan("pick up the red block")
    assert request_approval(lift, auto_approve(RiskLevel.MEDIUM)).approver.startswith("auto")
    with pytest.raises(InvalidInputError, match="always need a person"):
        auto_approve(RiskLevel.HIGH)
    with pytest.raises(InvalidInputError):
        auto_approve("low")  # type: ignore[arg-type]


def test_auto_approve_hands_edits_to_the_person(planner: Planner, stack: Plan) -> None:
    console = ConsoleApprover(
        "ann", input=io.StringIO("set grasp offset to 9 cm\ny\n"), output=io.StringIO()
    )
    approved = request_approval(stack, auto_approve(person=console), planner=planner)
    assert approved.approver == "ann"
    assert "Edit not applied" in console._io()[1].getvalue()  # type: ignore[attr-defined]


def test_always_approve_names_itself_in_the_log(tmp_path: Path, stack: Plan) -> None:
    log = AuditLog(tmp_path / "audit.jsonl")
    approved = request_approval(stack, always_approve, audit=log)
    assert approved.approver == ALWAYS_APPROVE_NAME
    records = [json.loads(line) for line in log.path.read_text().splitlines()]
    assert [r["event"] for r in records] == ["plan", "decision"]
    assert records[1]["data"]["approver"] == ALWAYS_APPROVE_NAME
    assert "benchmark" in ALWAYS_APPROVE_NAME


def test_the_gate_logs_plans_edits_and_decisions(
    tmp_path: Path, planner: Planner, stack: Plan
) -> None:
    log = AuditLog(tmp_path / "audit.jsonl")
    decide = approver(
        Decision.edit("set grasp offset to 9 cm", approver="ann"),
        Decision.edit("remove step 25", approver="ann"),
        Decision.reject("changed my mind", approver="ann"),
    )
    with pytest.raises(ApprovalError):
        request_approval(stack, decide, planner=planner, audit=log)
    events = [json.loads(line)["event"] for line in log.path.read_text().splitlines()]
    assert events == [
        "plan",
        "decision",
        "edit_refused",
        "plan",
        "decision",
        "edit",
        "plan",
        "decision",
    ]
    assert verify(log.path, head=log.head).ok
