"""The push primitives (hammr.agents.motion.push): the tool comes down behind the block on the
side away from the target, pushes along the line with its fingers across it (or with the yaw
a fixed wrist has), and a push the object holds back without gaining fails at once."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
from fake_backend import FakeBackend
from test_motion_agent import cube

from hammr.agents import MotionAgent
from hammr.agents.perception import SceneEstimate
from hammr.approval import always_approve, request_approval
from hammr.backend import Capabilities
from hammr.perception.ground import Object3D
from hammr.planner import Planner

COMMAND = "push the red block to the green target"


def _square(xy: tuple[float, float]) -> Object3D:
    return Object3D(
        "green target square",
        np.array([*xy, 0.0005]),
        0.001,
        0.0,
        np.array([0.06, 0.06, 0.001]),
        0.9,
        "green",
        ("front",),
        "plate",
    )


def _scene() -> SceneEstimate:  # the block 20 cm from the target, the push along +y
    return SceneEstimate(
        {
            "red cube": (cube("red cube", (0.5, -0.1), 0.0),),
            "green target square": (_square((0.5, 0.1)),),
        }
    )


def _moves(backend: FakeBackend) -> list[tuple[tuple[float, float, float], float | None]]:
    return [c[1] for c in backend.calls if c[0] == "move"]  # type: ignore[misc]


def test_the_tool_comes_down_behind_and_pushes_along_the_line_fingers_across() -> None:
    backend = FakeBackend()
    plan = Planner().plan(COMMAND)
    result = MotionAgent(backend).execute(request_approval(plan, always_approve), _scene())
    assert result.success, result
    moves = _moves(backend)
    (x0, y0, z0), yaw = moves[0]
    assert x0 == 0.5 and y0 < -0.1 - 0.025 - 0.03  # behind the block, away from the target
    assert z0 > 0.05  # above the block's top
    assert yaw is not None and math.isclose(abs(yaw), math.pi, abs_tol=1e-6)  # across +y
    pushes = [p for p, _ in moves[2:-1]]
    assert all(p[0] == 0.5 for p in pushes) and all(p[2] < 0.05 for p in pushes)
    ys = [p[1] for p in pushes]
    assert ys[:-1] == sorted(ys[:-1]) and ys[-1] < ys[-2]  # along +y, then back off
    assert max(b - a for a, b in itertools.pairwise(ys)) <= 0.025 + 1e-6
    assert moves[-1][0][2] > pushes[-1][2]  # then it rises


def test_a_wrist_that_cannot_turn_pushes_with_the_yaw_it_has() -> None:
    fixed = dataclasses.replace(Capabilities(), approach="down", max_tilt=0.0, yaw_range=None)
    backend = FakeBackend(capabilities=fixed)
    plan = Planner().plan(COMMAND)
    result = MotionAgent(backend).execute(request_approval(plan, always_approve), _scene())
    assert result.success, result
    assert all(yaw is None for _, yaw in _moves(backend))


def test_a_push_the_object_holds_back_without_gaining_fails_and_goes_no_further() -> None:
    backend = FakeBackend(fail_move=3)  # the first move along the line: blocked where it was
    plan = Planner().plan(COMMAND)
    result = MotionAgent(backend).execute(request_approval(plan, always_approve), _scene())
    assert not result.success
    assert "stuck" in str(result.error)
    assert len(_moves(backend)) == 3  # no further piece of the push, no rise
