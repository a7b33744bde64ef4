"""Positions found from colour alone (no depth): shown as such, reached, never grasped at."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from fake_backend import FakeBackend
from test_motion_agent import approved, cube, zone

from hammr.agents import MotionAgent, SceneEstimate
from hammr.approval import always_approve, request_approval
from hammr.errors import MotionError
from hammr.perception.ground import Object3D


def sphere(source: str) -> Object3D:
    return Object3D(
        "red sphere",
        np.array([0.45, 0.05, 0.3]),
        0.325,
        None,
        np.full(3, 0.05),
        0.4,
        "red",
        ("front", "overhead"),
        "sphere",
        source=source,  # type: ignore[arg-type]
    )


def test_a_lift_target_from_colour_is_shown_as_such_and_used_as_a_goal() -> None:
    backend = FakeBackend()
    target = replace(zone(), source="rgb-triangulated", confidence=0.45)
    scene = SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (target,)})
    plan = approved("pick up the red block and lift it up to the target").plan
    grounded = MotionAgent(backend).ground(plan, scene)
    shown = {o.phrase: o for o in grounded.objects}
    assert shown["lift target"].source == "rgb-triangulated"
    assert shown["red cube"].source == "depth"
    text = grounded.to_text()
    line = next(t for t in text.splitlines() if "lift target" in t and " at " in t)
    assert "colour alone" in line and "less certain" in line
    assert "colour alone" not in next(t for t in text.splitlines() if "red cube#" in t)
    assert scene.summary()["lift target"][0]["source"] == "rgb-triangulated"


def test_a_reach_goal_from_colour_is_reached() -> None:
    backend = FakeBackend()
    scene = SceneEstimate({"red sphere": (sphere("rgb-size"),)})
    plan = approved("reach the red target").plan
    sealed = request_approval(
        plan, always_approve, ground=lambda p: MotionAgent(backend).ground(p, scene)
    )
    result = MotionAgent(backend).execute(sealed, scene)
    assert result.success, result.error


@pytest.mark.parametrize("source", ["rgb-size", "rgb-triangulated"])
def test_a_grasp_at_a_position_from_colour_is_refused_before_anything_moves(source: str) -> None:
    backend = FakeBackend()
    block = replace(cube("red cube", (0.5, -0.1)), source=source)
    scene = SceneEstimate({"red cube": (block,), "lift target": (zone(),)})
    plan = approved("pick up the red block and lift it up to the target").plan
    with pytest.raises(MotionError, match="colour alone"):
        MotionAgent(backend).ground(plan, scene)
    assert backend.motions() == []
