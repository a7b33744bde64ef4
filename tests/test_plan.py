"""The data of a plan (hammr.plan): validation, digest, JSON round trip, rendering."""

from __future__ import annotations

import copy
import json
import pickle

import pytest
from pydantic import ValidationError

from hammr.errors import InvalidInputError
from hammr.plan import Category, Parameter, Plan, Primitive, RiskLevel, Step, format_length
from hammr.planner import Planner


@pytest.fixture(scope="module")
def stack_plan() -> Plan:
    return Planner().plan("stack 3 green blocks")


def test_json_round_trip_keeps_content_and_digest(stack_plan: Plan) -> None:
    again = Plan.model_validate_json(stack_plan.model_dump_json())
    assert again == stack_plan
    assert again.digest == stack_plan.digest
    assert again.parameters["grasp_offset"] == stack_plan.parameters["grasp_offset"]


def test_digest_is_sha256_of_content_without_metadata(stack_plan: Plan) -> None:
    assert len(stack_plan.digest) == 64
    assert stack_plan.is_intact()
    data = stack_plan.model_dump(mode="json")
    data["metadata"] = {"note": "not part of the digest"}
    assert Plan.model_validate(data).digest == stack_plan.digest


def test_tampered_json_fails_validation(stack_plan: Plan) -> None:
    data = json.loads(stack_plan.model_dump_json())
    data["parameters"]["grasp_offset"]["value"] = 0.03
    with pytest.raises(ValidationError, match="digest does not match"):
        Plan.model_validate(data)
    data["digest"] = ""
    recomputed = Plan.model_validate(data)
    assert recomputed.digest != stack_plan.digest


def test_plan_is_frozen(stack_plan: Plan) -> None:
    with pytest.raises(ValidationError):
        stack_plan.risk = RiskLevel.LOW  # type: ignore[misc]
    with pytest.raises(TypeError):
        stack_plan.parameters["grasp_offset"] = stack_plan.parameters["lift_height"]  # type: ignore[index]
    with pytest.raises(ValidationError):
        stack_plan.steps[0].justification = "x"  # type: ignore[misc]


def test_in_place_alteration_is_detected(stack_plan: Plan) -> None:
    altered = copy.deepcopy(stack_plan)
    assert altered.is_intact()
    object.__setattr__(altered, "steps", altered.steps[:-1])
    assert not altered.is_intact()
    assert altered.compute_digest() != stack_plan.digest


def test_plan_pickles_and_copies(stack_plan: Plan) -> None:
    assert pickle.loads(pickle.dumps(stack_plan)) == stack_plan
    assert copy.deepcopy(stack_plan) == stack_plan


def _step(index: int, target: str | None = None, params: tuple[str, ...] = ()) -> Step:
    return Step(
        index=index,
        primitive=Primitive.MOVE_TO,
        target=target,
        parameters=params,
        justification="j",
    )


def _plan(**changes: object) -> Plan:
    base: dict[str, object] = {
        "command": "reach the red target",
        "category": Category.REACH,
        "color": "red",
        "count": 1,
        "objects": ("red sphere",),
        "destination": None,
        "task": "reach_target",
        "steps": (_step(1, "red sphere"),),
        "risk": RiskLevel.LOW,
        "risk_reason": "r",
    }
    base.update(changes)
    return Plan.model_validate(base)


def test_plan_validation_rules() -> None:
    assert _plan().version == 1
    with pytest.raises(ValidationError, match="maps to task"):
        _plan(task="stack_blocks")
    with pytest.raises(ValidationError, match="numbered"):
        _plan(steps=(_step(2, "red sphere"),))
    with pytest.raises(ValidationError, match="not in the plan"):
        _plan(steps=(_step(1, "blue sphere"),))
    with pytest.raises(ValidationError, match="lacks"):
        _plan(steps=(_step(1, "red sphere", ("approach_height",)),))
    with pytest.raises(ValidationError, match="version"):
        _plan(version=2)
    with pytest.raises(ValidationError, match="64 lowercase hex"):
        _plan(digest="abc")
    with pytest.raises(ValidationError):
        _plan(steps=())
    with pytest.raises(ValidationError):
        _plan(unknown_field=1)


def test_parameter_validation() -> None:
    ok = Parameter(name="lift_height", value=0.1, min=0.05, max=0.2, default=0.1, description="d")
    assert ok.unit == "m"
    for bad in (
        {"value": 0.3},
        {"value": float("nan")},
        {"min": 0.3},
        {"default": 0.01},
        {"name": "Lift Height"},
        {"unit": "cm"},
    ):
        fields = {
            "name": "lift_height",
            "value": 0.1,
            "min": 0.05,
            "max": 0.2,
            "default": 0.1,
            "description": "d",
            **bad,
        }
        with pytest.raises(ValidationError):
            Parameter.model_validate(fields)


def test_risk_levels_are_ordered() -> None:
    assert RiskLevel.LOW < RiskLevel.MEDIUM < RiskLevel.HIGH
    assert RiskLevel.HIGH >= RiskLevel.HIGH
    assert max(RiskLevel) is RiskLevel.HIGH
    with pytest.raises(TypeError):
        assert RiskLevel.LOW < "medium"  # type: ignore[operator]


def test_text_rendering_shows_everything_a_person_needs(stack_plan: Plan) -> None:
    text = str(stack_plan)
    assert text == stack_plan.to_text()
    assert "stack_blocks" in text and "HIGH" in text and stack_plan.risk_reason in text
    for step in stack_plan.steps:
        assert step.justification in text
    for p in stack_plan.parameters.values():
        assert p.name in text and p.describe_range() in text
    assert "Edit history" in text and "AWAITING APPROVAL" in text
    assert stack_plan.digest in text


def test_markdown_rendering(stack_plan: Plan) -> None:
    md = stack_plan.to_markdown()
    assert md.startswith("## Plan v1")
    assert "| `grasp_offset` |" in md and "### Edit history" in md
    assert "AWAITING APPROVAL" in md
    assert md.count("\n1. ") == 1 and f"\n{len(stack_plan.steps)}. " in md


def test_place_height_adds_the_clearance_per_block_below(stack_plan: Plan) -> None:
    # the blocks' own heights are measured (the Motion agent adds them); the plan holds only
    # the release height and the clearance left per block
    places = [s for s in stack_plan.steps if s.primitive is Primitive.PLACE]
    assert [stack_plan.place_height(s) for s in places] == pytest.approx([0.01] * 3)
    wider = Planner().edit(stack_plan, "set the stack clearance to 4 mm")
    places = [s for s in wider.steps if s.primitive is Primitive.PLACE]
    assert [wider.place_height(s) for s in places] == pytest.approx([0.01, 0.014, 0.018])
    with pytest.raises(InvalidInputError, match="needs a PLACE step"):
        stack_plan.place_height(stack_plan.steps[0])
    with pytest.raises(InvalidInputError, match="no parameter"):
        stack_plan.value("push_depth")


def test_format_length() -> None:
    assert format_length(0.15) == "15 cm"
    assert format_length(0.015) == "1.5 cm"
    assert format_length(0.003) == "3 mm"
