"""Grasp yaw from points: narrow side, free landing spots for the fingers, room for the hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fake_backend import PANDA_LIKE

from hammr.agents.grasp import (
    best_grasp,
    choose_grasp_yaw,
    fit_yaw,
    footprint_extent,
    nearest_yaw_in_range,
    reach,
)
from hammr.backend import GripperGeometry


def box_points(centre, size, yaw=0.0, spacing=0.003):
    """Points on the top face and sides of a box standing on z = 0 (base frame, m)."""
    sx, sy, sz = size
    xs = np.arange(-sx / 2, sx / 2 + 1e-9, spacing)
    ys = np.arange(-sy / 2, sy / 2 + 1e-9, spacing)
    zs = np.arange(0.005, sz + 1e-9, spacing)
    top = [(x, y, sz) for x in xs for y in ys]
    sides = [(x, s * sy / 2, z) for x in xs for z in zs for s in (-1, 1)]
    sides += [(s * sx / 2, y, z) for y in ys for z in zs for s in (-1, 1)]
    local = np.array(top + sides)
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    xy = local[:, :2] @ rot.T + np.asarray(centre)[:2]
    return np.column_stack([xy, local[:, 2]])


def axis_angle(a: float, b: float) -> float:
    """Difference of two finger-axis yaws, modulo pi, in [0, pi/2]."""
    d = abs((a - b + math.pi / 2) % math.pi - math.pi / 2)
    return d


@pytest.mark.parametrize("yaw", [0.0, 0.4, -1.1])
def test_closes_across_the_narrow_side(yaw: float) -> None:
    pts = box_points((0.5, 0.0), (0.05, 0.11, 0.035), yaw)
    chosen = choose_grasp_yaw(pts, np.array([0.5, 0.0]), 0.02, gripper=PANDA_LIKE)
    assert chosen is not None
    assert axis_angle(chosen, yaw) < math.radians(6)  # the box's x side is the narrow one


def test_avoids_a_neighbour_where_a_finger_would_land() -> None:
    cube = box_points((0.5, 0.0), (0.05, 0.05, 0.05))
    neighbour = box_points((0.5 + 0.07, 0.0), (0.03, 0.03, 0.05))  # right beside +x
    chosen = choose_grasp_yaw(
        np.vstack([cube, neighbour]), np.array([0.5, 0.0]), 0.035, gripper=PANDA_LIKE
    )
    assert chosen is not None
    assert axis_angle(chosen, math.pi / 2) < math.radians(20)  # fingers along y instead


def test_keeps_the_hand_clear_of_a_tall_neighbour() -> None:
    low = box_points((0.5, 0.0), (0.05, 0.05, 0.035))
    tall = box_points((0.5, 0.085), (0.05, 0.05, 0.09))  # under the hand if it spans y
    chosen = choose_grasp_yaw(
        np.vstack([low, tall]), np.array([0.5, 0.0]), 0.02, gripper=PANDA_LIKE
    )
    assert chosen is not None
    assert axis_angle(chosen, 0.0) < math.radians(20)


def test_too_few_points_gives_no_answer() -> None:
    assert choose_grasp_yaw(np.zeros((3, 3)), np.zeros(2), 0.02, gripper=PANDA_LIKE) is None


def test_reach_covers_the_hand() -> None:
    assert reach(PANDA_LIKE) > PANDA_LIKE.hand_half_length


def test_a_yaw_is_turned_by_pi_into_the_range() -> None:
    assert fit_yaw(2.5, (-math.pi, math.pi)) == pytest.approx(2.5)
    assert fit_yaw(2.5, (-2.0, 0.5)) == pytest.approx(2.5 - math.pi)
    assert fit_yaw(-3.0, (0.0, 1.0)) == pytest.approx(-3.0 + math.pi)
    assert fit_yaw(1.2, (-0.5, 0.5)) is None  # neither 1.2 nor 1.2 - pi fits
    assert fit_yaw(0.3, None) is None
    # Nearest end by finger axis: 1.2 is 0.7 from +0.5, and 1.2 - pi is 1.44 from -0.5.
    assert nearest_yaw_in_range(1.2, (-0.5, 0.5)) == pytest.approx(0.5)
    assert nearest_yaw_in_range(-1.4, (-0.5, 0.5)) == pytest.approx(-0.5)


def test_the_best_grasp_within_a_narrow_wrist_range() -> None:
    pts = box_points((0.5, 0.0), (0.05, 0.11, 0.035), 1.2)  # narrow side wants yaw 1.2
    grasp = best_grasp(pts, np.array([0.5, 0.0]), 0.02, gripper=PANDA_LIKE, yaw_range=(-0.6, 0.6))
    assert grasp is not None and -0.6 <= grasp.yaw <= 0.6
    assert grasp.yaw == pytest.approx(0.6, abs=math.radians(6))  # as near 1.2 as it may go
    wide = best_grasp(pts, np.array([0.5, 0.0]), 0.02, gripper=PANDA_LIKE)
    assert wide is not None and axis_angle(wide.yaw, 1.2) < math.radians(6)


@pytest.mark.parametrize(("opening", "fits"), [(0.04, False), (0.12, True)])
def test_other_gripper_sizes(opening: float, fits: bool) -> None:
    """A 5 cm cube: a 4 cm gripper meets it wherever it comes down, a 12 cm one does not."""
    g = GripperGeometry(opening, 0.015, 0.012, 0.008, opening / 2 + 0.03, 0.02, 0.04)
    pts = box_points((0.5, 0.0), (0.05, 0.05, 0.05), 0.3)
    grasp = best_grasp(pts, np.array([0.5, 0.0]), 0.035, gripper=g)
    assert grasp is not None
    assert (grasp.obstructions == 0) is fits


def test_footprint_extent_along_the_closing_axis() -> None:
    size = np.array([0.04, 0.10, 0.05])
    assert footprint_extent(size, 0.0, 0.0) == pytest.approx(0.04)
    assert footprint_extent(size, 0.0, math.pi / 2) == pytest.approx(0.10)
    assert footprint_extent(size, None, 0.0) == pytest.approx(0.10)
