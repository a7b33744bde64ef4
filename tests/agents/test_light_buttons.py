"""A button named only by the light it switches must be the only button the scene holds."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.agents.perception import PerceptionAgent
from hammr.backend import Observation
from hammr.errors import PerceptionError
from hammr.perception.ground import Object3D
from hammr.planner import Planner


def _button(x: float) -> Object3D:
    return Object3D(
        phrase="button",
        position=np.array([x, 0.0, 0.01]),
        top_z=0.03,
        yaw=0.0,
        size=np.array([0.1, 0.1, 0.03]),
        confidence=0.9,
        color=None,
        cameras=("front",),
        kind="button",
        num_points=100,
    )


def _observation() -> Observation:
    return Observation(
        camera="front",
        rgb=np.zeros((4, 4, 3), np.uint8),
        depth=np.ones((4, 4), np.float32),
        points=np.zeros((4, 4, 3), np.float32),
        intrinsics=np.eye(3),
        T_base_camera=np.eye(4),
    )


def test_only_a_lights_colour_and_several_buttons_is_ambiguous(monkeypatch) -> None:
    plan = Planner().plan("push the button to turn on the green light")
    assert plan.color is None and plan.objects == ("button",)
    agent = PerceptionAgent()
    monkeypatch.setattr(agent, "locate", lambda obs, phrase: (_button(0.4), _button(0.6)))
    with pytest.raises(PerceptionError, match="2 buttons: it is ambiguous"):
        agent.perceive([_observation()], plan)
    calls: list[str] = []

    def one(obs: object, phrase: str, **hints: object) -> tuple[Object3D, ...]:
        calls.append(phrase)
        raise PerceptionError("stop after the check")  # the check passed: detection goes on

    monkeypatch.setattr(agent, "locate", lambda obs, phrase: (_button(0.4),))
    monkeypatch.setattr("hammr.agents.perception.detect_object_3d", one)
    with pytest.raises(PerceptionError, match="stop after the check"):
        agent.perceive([_observation()], plan)
    assert calls == ["button"]
