"""The protocol's tool frame has one home, shared by the simulator and the agents."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hammr.tool_frame import DOWN, tool_frame


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.4])
def test_straight_down_the_finger_axis_is_the_yaw_direction(yaw: float) -> None:
    frame = tool_frame(yaw)
    np.testing.assert_allclose(frame[:, 0], [math.cos(yaw), math.sin(yaw), 0.0], atol=1e-12)
    np.testing.assert_allclose(frame[:, 2], DOWN)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)


def test_a_tilted_approach_keeps_the_finger_axis_perpendicular_and_its_heading() -> None:
    tilt = math.radians(30.0)
    approach = np.array([math.sin(tilt), 0.0, -math.cos(tilt)])
    frame = tool_frame(math.pi / 2, approach)
    assert float(frame[:, 0] @ approach) == pytest.approx(0.0, abs=1e-12)
    assert math.atan2(frame[1, 0], frame[0, 0]) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("bad", [(0.0, 1.0, 0.0), (0.0, 0.0, -2.0)])
def test_no_frame_for_a_horizontal_or_unnormalised_approach(bad: tuple[float, ...]) -> None:
    with pytest.raises(ValueError):
        tool_frame(0.0, np.array(bad))


def test_the_simulator_uses_this_frame() -> None:
    from hammr.sim import controller, tool_pose

    assert controller.tool_frame is tool_frame
    frame = tool_frame(0.3)
    site = tool_pose.tool_rotation(0.3)
    np.testing.assert_allclose(tool_pose.site_to_tool(site), frame)
