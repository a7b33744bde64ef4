"""Pose from points: footprint, yaw, sphere fit, visible-surface correction, outliers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.localize import estimate_pose, fit_sphere, footprint, reject_outliers


def _cube_surface(centre, edge, yaw, rng, table_z=0.0, faces=("top", "+x", "+y")):
    """Points on the visible faces of a cube standing on the table (as a camera sees them)."""
    h = edge / 2
    pts = []
    for face in faces:
        a, b = rng.uniform(-h, h, (2, 400))
        if face == "top":
            local = np.column_stack([a, b, np.full_like(a, h)])
        elif face == "+x":
            local = np.column_stack([np.full_like(a, h), a, b])
        else:
            local = np.column_stack([a, np.full_like(a, h), b])
        pts.append(local)
    p = np.concatenate(pts)
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return p @ R.T + np.array([centre[0], centre[1], table_z + h])


@pytest.mark.parametrize("yaw", [0.0, 0.3, -0.7, 1.2])
def test_cube_centre_and_yaw_from_three_visible_faces(yaw: float) -> None:
    rng = np.random.default_rng(1)
    pts = _cube_surface((0.4, -0.1), 0.05, yaw, rng, table_z=0.02)
    pose = estimate_pose(pts, "cube", table_z=0.02)
    np.testing.assert_allclose(pose.position, [0.4, -0.1, 0.045], atol=1.5e-3)
    assert pose.top_z == pytest.approx(0.07, abs=1e-3)
    err = (pose.yaw - yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
    assert abs(err) < math.radians(2.0)
    assert -math.pi / 4 <= pose.yaw < math.pi / 4
    np.testing.assert_allclose(pose.size, [0.05, 0.05, 0.05], atol=2e-3)


def test_cube_on_another_block_uses_its_edge() -> None:
    rng = np.random.default_rng(2)
    pts = _cube_surface((0.3, 0.2), 0.05, 0.2, rng, table_z=0.05, faces=("top",))
    pose = estimate_pose(pts, "cube", table_z=0.0)
    assert pose.position[2] == pytest.approx(0.075, abs=2e-3)


def test_sphere_fit_from_a_cap() -> None:
    rng = np.random.default_rng(3)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[d[:, 0] > 0.2]  # the side a camera sees
    centre = np.array([0.5, 0.1, 0.3])
    c, r, rms = fit_sphere(centre + 0.025 * d)
    np.testing.assert_allclose(c, centre, atol=1e-9)
    assert r == pytest.approx(0.025) and rms < 1e-9
    pose = estimate_pose(centre + 0.025 * d, "sphere", table_z=0.0)
    assert pose.yaw is None
    np.testing.assert_allclose(pose.position, centre, atol=1e-6)


def test_outliers_are_dropped_and_nan_rows_too() -> None:
    rng = np.random.default_rng(4)
    p = rng.uniform(-0.02, 0.02, (200, 3))
    p = np.vstack([p, [[1.0, 1.0, 1.0]], [[np.nan, 0, 0]]])
    kept = reject_outliers(p)
    assert kept.shape[0] == 200


def test_footprint_of_a_rotated_rectangle() -> None:
    rng = np.random.default_rng(5)
    local = np.column_stack([rng.uniform(-0.1, 0.1, 2000), rng.uniform(-0.03, 0.03, 2000)])
    c, s = math.cos(0.5), math.sin(0.5)
    xy = local @ np.array([[c, -s], [s, c]]).T + [0.2, 0.3]
    centre, sides, yaw = footprint(xy)
    np.testing.assert_allclose(centre, [0.2, 0.3], atol=2e-3)
    assert sorted(sides) == pytest.approx([0.06, 0.2], abs=3e-3)
    long_yaw = yaw if sides[0] > sides[1] else yaw - math.pi / 2
    assert abs((long_yaw - 0.5 + math.pi / 2) % math.pi - math.pi / 2) < 0.02


def test_too_few_points_raise() -> None:
    with pytest.raises(PerceptionError):
        estimate_pose(np.zeros((3, 3)), "cube", 0.0)
    with pytest.raises(InvalidInputError):
        estimate_pose(np.zeros((5, 2)), "cube", 0.0)
