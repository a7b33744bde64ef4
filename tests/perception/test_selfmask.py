"""The robot self-filter: the mask as given, else the hand from the tool pose; each caller's own."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from synthetic import ABOVE, TABLE, Box, Scene, render

from hammr.colors import COLORS
from hammr.perception.selfmask import ToolPose, robot_pixels


def _scene() -> Scene:
    hand = Box((0.45, 0.0, 0.2), (0.05, 0.2, 0.06), COLORS["gray"], robot=True)
    return Scene([TABLE, hand, Box((0.6, 0.1, 0.025), (0.05, 0.05, 0.05), COLORS["red"])])


def test_the_robot_mask_is_used_widened_and_each_caller_gets_a_copy() -> None:
    obs = render(_scene(), ABOVE)
    assert obs.robot_mask is not None
    first = robot_pixels(obs)
    assert first.sum() > obs.robot_mask.sum() and not (obs.robot_mask & ~first).any()
    first[...] = False  # the caller's own copy: the next call is not changed by it
    again = robot_pixels(obs)
    assert again.any() and again is not first
    assert robot_pixels(obs, grow=0).sum() == obs.robot_mask.sum()


def test_without_a_mask_the_tool_pose_decides() -> None:
    obs = render(_scene(), ABOVE, mask=False)
    assert not robot_pixels(obs).any()  # neither a mask nor a tool pose: nothing removed
    down = np.diag([1.0, -1.0, -1.0])  # approach axis pointing down
    at_hand = ToolPose(position=np.array([0.45, 0.0, 0.12]), rotation=down, opening=0.08)
    elsewhere = replace(at_hand, position=np.array([0.0, 0.5, 0.12]))
    near = robot_pixels(obs, at_hand)
    assert near.any()
    assert not (near & robot_pixels(obs, elsewhere)).any()
    np.testing.assert_array_equal(robot_pixels(obs, at_hand), near)
