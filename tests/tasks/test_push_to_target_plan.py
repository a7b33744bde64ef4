"""push_to_target's planning side: words, steps, risk, parameters and their units, edits, and
the sequence rule a push must keep."""

from __future__ import annotations

import pytest

from hammr.approval import always_approve, request_approval
from hammr.errors import EditError, PlanningError
from hammr.language import parse_command
from hammr.plan import Category, Parameter, Primitive, RiskLevel
from hammr.planner import Planner
from hammr.templates import check_sequence

P = Primitive
SLIDE = Category("slide")


@pytest.mark.parametrize(
    ("command", "block", "target"),
    [
        ("push the red block to the green target", "red cube", "green target square"),
        ("slide the blue cube onto the yellow target", "blue cube", "yellow target square"),
        ("shove the red block over to the target", "red cube", "target square"),
        (
            "nudge the cyan block onto the magenta target square",
            "cyan cube",
            "magenta target square",
        ),
    ],
)
def test_push_commands_plan_a_push(command: str, block: str, target: str) -> None:
    spec = parse_command(command)
    assert (spec.category, spec.objects, spec.destination) == (SLIDE, (block,), target)


@pytest.mark.parametrize(
    ("command", "why"),
    [
        ("push the red block", "picked up"),  # no target: not a push to a target
        ("push the red block to the green target and the blue target", "one target"),
        ("push the block to the green target", "which block"),
        ("push the red block to the green and blue target", "several colours"),
        ("push the red button", None),  # still the button press
    ],
)
def test_push_refusals_and_the_button(command: str, why: str | None) -> None:
    if why is None:
        assert parse_command(command).category == Category.PRESS
        return
    with pytest.raises(PlanningError, match=why):
        parse_command(command)


def test_the_plan_comes_down_behind_pushes_with_closed_fingers_and_rises() -> None:
    plan = Planner().plan("push the red block to the green target")
    assert plan.task == "push_to_target" and plan.category == SLIDE
    assert [s.primitive for s in plan.steps] == [
        P.APPROACH_BEHIND,
        P.CLOSE_GRIPPER,
        P.PUSH_TO,
        P.RETRACT,
    ]
    assert plan.steps[0].target == "red cube"
    assert plan.steps[2].target == "green target square"
    assert "away from the green target square" in plan.steps[0].justification
    assert "push_speed = 5 cm/s" in plan.steps[2].justification
    assert plan.risk is RiskLevel.MEDIUM and "moved" in plan.risk_reason
    approved = request_approval(plan, always_approve)  # the gate derives it again
    assert approved.plan.digest == plan.digest


def test_parameters_have_ranges_and_the_speed_its_unit() -> None:
    params = Planner().plan("push the red block to the green target").parameters
    assert set(params) == {
        "approach_height",
        "push_standoff",
        "push_height",
        "push_speed",
        "push_overshoot",
    }
    assert params["push_speed"].unit == "m/s" and params["push_height"].unit == "m"
    for p in params.values():
        assert p.min < p.max and p.min <= p.default <= p.max
    text = Planner().plan("push the red block to the green target").to_text()
    assert "0.05 m/s (5 cm/s)" in text and "2 cm/s to 10 cm/s" in text


def test_a_speed_is_edited_in_speed_units_and_approved() -> None:
    planner = Planner()
    plan = planner.plan("push the red block to the green target")
    faster = planner.edit(plan, "set push speed to 8 cm/s")
    assert faster.parameters["push_speed"].value == pytest.approx(0.08)
    slower = planner.edit(plan, "decrease the push speed by 2 centimetres per second")
    assert slower.parameters["push_speed"].value == pytest.approx(0.03)
    assert request_approval(faster, always_approve).plan.digest == faster.digest
    with pytest.raises(EditError, match="is a speed"):
        planner.edit(plan, "set push speed to 8 cm")
    with pytest.raises(EditError, match="is a length"):
        planner.edit(plan, "set push height to 2 cm/s")
    with pytest.raises(EditError, match=r"between 0\.02 m/s and 0\.1 m/s"):
        planner.edit(plan, "set push speed to 0.5 m/s")


def test_a_speed_parameter_refuses_a_value_outside_its_range() -> None:
    with pytest.raises(ValueError, match="m/s is outside its range"):
        Parameter(
            name="push_speed", value=0.5, unit="m/s", min=0.02, max=0.1, default=0.05,
            description="speed",
        )  # fmt: skip


@pytest.mark.parametrize(
    ("edit", "why"),
    [
        ("remove step 2", "fingers closed first"),
        ("remove step 1", "APPROACH_BEHIND"),
        ("remove step 3", "must push the red cube"),
        ("remove step 4", "raised off the red cube"),
    ],
)
def test_the_sequence_rule_holds_a_push_together(edit: str, why: str) -> None:
    planner = Planner()
    plan = planner.plan("push the red block to the green target")
    with pytest.raises(EditError, match=why):
        planner.edit(plan, edit)


def test_no_sideways_move_while_the_tool_is_down_after_a_push() -> None:
    spec = parse_command("push the red block to the green target")
    plan = Planner().plan("push the red block to the green target")
    steps = list(plan.steps)
    again = steps[0].model_copy(update={"index": 4})
    with pytest.raises(EditError, match="sideways while the tool is down"):
        check_sequence(spec, [*steps[:3], again])
