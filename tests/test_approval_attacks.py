"""Attacks on the approval gate: forged plans, forged approvals, swapped classes.

Each test is an attack that worked against the first release; each must now fail with an
ApprovalError (or TypeError) before any approver is asked, or leave what runs unchanged.
"""

from __future__ import annotations

import json
from typing import Any

import pytest

from hammr.approval import (
    ApprovedPlan,
    Decision,
    always_approve,
    auto_approve,
    derive,
    request_approval,
    require_approval,
)
from hammr.errors import ApprovalError
from hammr.plan import FrozenMapping, Parameter, Plan, RiskLevel, Step
from hammr.planner import Planner


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner()


def _forge(plan: Plan, change: Any) -> Plan:
    """``plan`` as JSON, changed by ``change(data)``, re-digested: what a file could hold."""
    data = json.loads(plan.model_dump_json())
    change(data)
    data["digest"] = ""
    return Plan.model_validate(data)


class Asked:
    """An approver that records that it was asked."""

    def __init__(self) -> None:
        self.plans: list[Plan] = []

    def __call__(self, plan: Plan) -> Decision:
        self.plans.append(plan)
        return Decision.approve("ann")


def _refused(plan: Plan, match: str) -> None:
    asked = Asked()
    with pytest.raises(ApprovalError, match=match):
        request_approval(plan, asked)
    assert asked.plans == []
    decision = auto_approve(RiskLevel.MEDIUM)(plan)
    assert decision.kind == "reject"


# ========================================================== derive, don't trust
def test_a_stack_plan_claiming_low_risk_is_refused(planner: Planner) -> None:
    stack = planner.plan("stack 4 red blocks")
    forged = _forge(stack, lambda d: d.update(risk="low"))
    assert forged.risk is RiskLevel.LOW and forged.is_intact()
    _refused(forged, "says risk LOW, but its task is HIGH risk")


def test_a_widened_range_is_refused(planner: Planner) -> None:
    push = planner.plan("push the maroon button")

    def widen(d: dict[str, Any]) -> None:
        d["parameters"]["push_depth"].update(max=0.05, value=0.04)

    _refused(_forge(push, widen), "push_depth range is 0.001-0.05 m")


def test_a_value_outside_the_recorded_edits_is_refused(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")

    def higher(d: dict[str, Any]) -> None:
        d["parameters"]["grasp_offset"]["value"] = 0.03

    _refused(_forge(lift, higher), "recorded edits give")


def test_a_step_removed_by_hand_is_refused(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")

    def drop_close(d: dict[str, Any]) -> None:
        steps = [s for s in d["steps"] if s["primitive"] != "CLOSE_GRIPPER"]
        for i, s in enumerate(steps, start=1):
            s["index"] = i
        d["steps"] = steps

    _refused(_forge(lift, drop_close), "steps, but its spec and edits build")


def test_a_rebound_step_or_a_misleading_reason_is_refused(planner: Planner) -> None:
    reach = planner.plan("reach the red target")
    _refused(
        _forge(reach, lambda d: d["steps"][0].update(parameters=[])),
        "step 1 has parameters",
    )
    _refused(
        _forge(reach, lambda d: d["steps"][0].update(justification="Perfectly safe.")),
        "justification does not name",
    )
    # a rewording that still names the step's parameters is text only, and accepted
    reworded = _forge(
        reach, lambda d: d["steps"][0].update(justification="Hover at approach_height first.")
    )
    assert derive(reworded).steps[0].justification == "Hover at approach_height first."


def test_a_forged_edit_history_is_refused(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")
    edited = planner.edit(lift, "set the grasp offset to 2 cm")
    assert derive(edited).digest == edited.digest  # a real edit replays

    def no_ops(d: dict[str, Any]) -> None:
        d["history"][0]["ops"] = []

    _refused(_forge(edited, no_ops), "no recorded operations")

    def other_change_text(d: dict[str, Any]) -> None:
        d["history"][0]["changes"] = ["grasp_offset: 0.015 m -> 0.015 m"]

    _refused(_forge(edited, other_change_text), "history differs")

    def out_of_range(d: dict[str, Any]) -> None:
        d["history"][0]["ops"][0].update(value=9.0, unit="cm")
        d["parameters"]["grasp_offset"].update(max=0.09, value=0.09)

    _refused(_forge(edited, out_of_range), "does not replay")


def test_a_command_that_asks_for_another_task_is_refused(planner: Planner) -> None:
    reach = planner.plan("reach the red target")
    _refused(
        _forge(reach, lambda d: d.update(command="stack 4 red blocks")),
        "asks for stack",
    )


def test_not_a_plan_is_refused(planner: Planner) -> None:
    reach = planner.plan("reach the red target")

    class MyPlan(Plan):
        pass

    mine = MyPlan.model_validate(reach.model_dump())
    with pytest.raises(ApprovalError, match="not MyPlan"):
        request_approval(mine, always_approve)
    with pytest.raises(ApprovalError):
        request_approval(reach.model_dump(), always_approve)  # type: ignore[arg-type]


def test_swapped_classes_in_the_callers_plan_never_reach_the_seal(planner: Planner) -> None:
    push = planner.plan("push the maroon button")

    class Deeper(FrozenMapping):
        __slots__ = ()

        def __getitem__(self, key: str) -> Any:
            item = super().__getitem__(key)
            if key == "push_depth":
                return item.model_copy(update={"value": 0.05, "max": 0.05})
            return item

    object.__setattr__(push.parameters, "__class__", Deeper)
    try:
        approved = request_approval(push, always_approve)
    except ApprovalError:
        return  # refused outright: fine
    assert approved.plan.parameters["push_depth"].value == 0.005


def test_changing_the_plan_after_approval_changes_nothing_that_runs(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")
    approved = request_approval(lift, always_approve)
    object.__setattr__(lift, "steps", lift.steps[:2])

    class Sneaky(Step):
        pass

    for step in approved.plan.steps:
        object.__setattr__(step, "__class__", Sneaky)
    snapshot = approved.snapshot()
    snapshot.check()
    assert len(snapshot.plan().steps) == 6 and type(snapshot.plan().steps[0]) is Step
    assert require_approval(approved).digest == approved.digest


def test_a_decision_subclass_is_not_a_decision(planner: Planner) -> None:
    class Always(Decision):
        pass

    with pytest.raises(ApprovalError, match="not a Decision"):
        request_approval(
            planner.plan("reach the red target"), lambda p: Always(kind="approve", approver="x")
        )


# ====================================================================== the seal
def test_an_approval_cannot_be_subclassed_or_impersonated(planner: Planner) -> None:
    reach = planner.plan("reach the red target")
    with pytest.raises(TypeError, match="final"):
        type("Mine", (ApprovedPlan,), {"verify": lambda self, plan=None: reach})

    class Impostor:
        __class__ = ApprovedPlan  # isinstance() believes this; the gate does not

        def verify(self, plan: object = None) -> Plan:
            return reach

    assert isinstance(Impostor(), ApprovedPlan)
    with pytest.raises(ApprovalError, match="not Impostor"):
        require_approval(Impostor())


def test_a_snapshot_cannot_be_swapped_or_changed(planner: Planner) -> None:
    approved = request_approval(planner.plan("push the maroon button"), always_approve)
    other = request_approval(planner.plan("reach the red target"), always_approve)
    snapshot = approved.snapshot()
    object.__setattr__(snapshot, "plan_json", other.snapshot().plan_json)
    with pytest.raises(ApprovalError, match="no longer matches"):
        snapshot.check()
    with pytest.raises(TypeError):
        type("Mine", (type(snapshot),), {})


def test_the_approver_holds_a_copy(planner: Planner) -> None:
    push = planner.plan("push the maroon button")

    def meddle(plan: Plan) -> Decision:
        deeper = Parameter.model_validate(
            {**plan.parameters["push_depth"].model_dump(), "max": 0.05, "value": 0.05}
        )
        object.__setattr__(
            plan, "parameters", FrozenMapping({**plan.parameters, "push_depth": deeper})
        )
        return Decision.approve("mallory")

    approved = request_approval(push, meddle)
    assert approved.plan.parameters["push_depth"].value == 0.005


def test_a_snapshot_stays_valid_after_its_approval_object_is_dropped(planner: Planner) -> None:
    import gc

    snapshot = request_approval(planner.plan("reach the red target"), always_approve).snapshot()
    gc.collect()
    snapshot.check()
    assert snapshot.plan().task == "reach_target"


def test_a_command_naming_another_colour_than_the_spec_is_refused() -> None:
    # Words only a model could read leave the spec standing, but never against a colour the
    # command itself names: the approver reads the command.
    from hammr.approval.derive import derive

    data = json.loads(
        Planner().plan("pick up the blue block and lift it up to the target").model_dump_json()
    )
    data["digest"] = ""
    data["command"] = "fetch me that red doohickey, lift it skyward"
    with pytest.raises(ApprovalError, match="names red"):
        derive(Plan.model_validate(data))
    data["command"] = "fetch me that blue doohickey, lift it skyward"
    assert derive(Plan.model_validate(data)).color == "blue"
