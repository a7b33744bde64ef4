"""Clear paths: straight where nothing is near, over the top of what is in the way."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hammr.agents.clearance import CLEARANCE, box_points, clear_route, in_the_way, safe_height

HAND = {"hang": 0.01, "radius": 0.1}


def test_box_points_cover_the_yawed_footprint_at_its_top() -> None:
    pts = box_points((0.5, 0.0, 0.0), (0.1, 0.04, 0.2), np.pi / 2, 0.2)
    assert np.all(pts[:, 2] == 0.2)
    assert np.ptp(pts[:, 0]) == pytest.approx(0.04) and np.ptp(pts[:, 1]) == pytest.approx(0.1)


def test_a_clear_path_stays_straight() -> None:
    block = box_points((0.5, 0.3, 0.0), (0.05, 0.05, 0.05), 0.0, 0.05)
    start, goal = np.array([0.4, -0.2, 0.2]), np.array([0.6, -0.2, 0.15])
    assert in_the_way(start, goal, block, **HAND) == 0
    route, level = clear_route(start, goal, block, **HAND)
    assert level is None and len(route) == 1 and np.allclose(route[0], goal)
    assert safe_height(start, goal, block, **HAND) == -np.inf


def test_a_blocked_path_goes_over_with_the_stated_clearance() -> None:
    tall = box_points((0.5, 0.0, 0.0), (0.2, 0.2, 0.19), 0.0, 0.19)  # a bin
    start, goal = np.array([0.2, 0.0, 0.12]), np.array([0.8, 0.0, 0.12])
    assert in_the_way(start, goal, tall, **HAND) > 0
    route, level = clear_route(start, goal, tall, **HAND)
    assert level == pytest.approx(0.19 + CLEARANCE + HAND["hang"])
    assert np.allclose(route[-1], goal)
    legs = [start, *route[:-1]]  # every leg before the last, vertical descent
    for a, b in itertools.pairwise(legs):
        assert in_the_way(a, b, tall, **HAND) == 0
    assert route[0][2] == pytest.approx(level) and np.allclose(route[0][:2], start[:2])


def test_from_higher_up_the_route_comes_down_towards_the_goal() -> None:
    tall = box_points((0.5, 0.0, 0.0), (0.1, 0.1, 0.15), 0.0, 0.15)
    start, goal = np.array([0.3, 0.0, 0.4]), np.array([0.62, 0.0, 0.1])
    route, level = clear_route(start, goal, tall, **HAND)
    assert level is not None and len(route) == 2
    assert route[0][2] == pytest.approx(level) and np.allclose(route[0][:2], goal[:2])
    assert in_the_way(start, route[0], tall, **HAND) == 0


def test_a_held_object_hanging_lower_needs_more_height() -> None:
    block = box_points((0.5, 0.0, 0.0), (0.05, 0.05, 0.05), 0.0, 0.05)
    start, goal = np.array([0.3, 0.0, 0.1]), np.array([0.7, 0.0, 0.1])
    assert in_the_way(start, goal, block, hang=0.01, radius=0.1) == 0
    assert in_the_way(start, goal, block, hang=0.045, radius=0.1) > 0


def test_points_where_the_hand_already_is_are_not_obstacles() -> None:
    start, goal = np.array([0.5, 0.0, 0.4]), np.array([0.3, 0.0, 0.3])
    own = box_points((0.5, 0.0, 0.0), (0.06, 0.02, 0.0), 0.0, 0.42)  # the fingers, unmasked
    route, level = clear_route(start, goal, own, **HAND)
    assert level is None and len(route) == 1
