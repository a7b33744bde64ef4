"""Grasp yaw from points: narrow side, free landing spots for the fingers, room for the hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hammr.agents.grasp import GripperGeometry, choose_grasp_yaw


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
    chosen = choose_grasp_yaw(pts, np.array([0.5, 0.0]), 0.02)
    assert chosen is not None
    assert axis_angle(chosen, yaw) < math.radians(6)  # the box's x side is the narrow one


def test_avoids_a_neighbour_where_a_finger_would_land() -> None:
    cube = box_points((0.5, 0.0), (0.05, 0.05, 0.05))
    neighbour = box_points((0.5 + 0.07, 0.0), (0.03, 0.03, 0.05))  # right beside +x
    chosen = choose_grasp_yaw(np.vstack([cube, neighbour]), np.array([0.5, 0.0]), 0.035)
    assert chosen is not None
    assert axis_angle(chosen, math.pi / 2) < math.radians(20)  # fingers along y instead


def test_keeps_the_hand_clear_of_a_tall_neighbour() -> None:
    low = box_points((0.5, 0.0), (0.05, 0.05, 0.035))
    tall = box_points((0.5, 0.085), (0.05, 0.05, 0.09))  # under the hand if it spans y
    chosen = choose_grasp_yaw(np.vstack([low, tall]), np.array([0.5, 0.0]), 0.02)
    assert chosen is not None
    assert axis_angle(chosen, 0.0) < math.radians(20)


def test_too_few_points_gives_no_answer() -> None:
    assert choose_grasp_yaw(np.zeros((3, 3)), np.zeros(2), 0.02) is None


def test_geometry_reach_covers_the_hand() -> None:
    g = GripperGeometry()
    assert g.reach > g.hand_half_length
