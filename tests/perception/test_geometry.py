"""Projection, back-projection and rigid transforms: round trips and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.perception.geometry import (
    backproject,
    depth_to_points_camera,
    invert_transform,
    points_base_from_depth,
    project_points,
    transform_points,
)

K = np.array([[600.0, 0.0, 319.5], [0.0, 600.0, 239.5], [0.0, 0.0, 1.0]])


def _pose(yaw: float, pitch: float, t: tuple[float, float, float]) -> np.ndarray:
    cz, sz, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Rx
    T[:3, 3] = t
    return T


def test_invert_transform_is_the_inverse() -> None:
    T = _pose(0.7, -2.1, (0.3, -0.2, 1.1))
    np.testing.assert_allclose(invert_transform(T) @ T, np.eye(4), atol=1e-12)


def test_transform_round_trip_and_nan_passes_through() -> None:
    T = _pose(-1.2, 0.4, (1.0, 2.0, 3.0))
    p = np.array([[0.1, 0.2, 0.3], [np.nan, 0.0, 0.0]])
    back = transform_points(invert_transform(T), transform_points(T, p))
    np.testing.assert_allclose(back[0], p[0], atol=1e-12)
    assert np.isnan(back[1]).all()


def test_project_then_backproject_recovers_base_points() -> None:
    rng = np.random.default_rng(0)
    T_base_camera = _pose(2.9, -2.0, (1.5, 0.1, 0.9))
    p_cam = np.column_stack([rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.2, 0.2, 50)])
    p_cam = np.column_stack([p_cam, rng.uniform(0.5, 2.0, 50)])
    p_base = transform_points(T_base_camera, p_cam)
    uv, depth = project_points(p_base, K, T_base_camera)
    np.testing.assert_allclose(depth, p_cam[:, 2], atol=1e-12)
    back = transform_points(T_base_camera, backproject(uv, depth, K))
    np.testing.assert_allclose(back, p_base, atol=1e-9)


def test_known_point_lands_on_the_principal_point() -> None:
    T = np.eye(4)
    uv, depth = project_points([0.0, 0.0, 2.0], K, T)
    np.testing.assert_allclose(uv, [319.5, 239.5])
    assert depth == pytest.approx(2.0)


def test_points_behind_the_camera_get_nan_pixels() -> None:
    uv, depth = project_points([0.0, 0.0, -1.0], K, np.eye(4))
    assert np.isnan(uv).all() and depth < 0


def test_depth_map_to_points_and_no_hit_is_nan() -> None:
    depth = np.full((4, 5), 1.5)
    depth[0, 0] = 0.0
    pts = depth_to_points_camera(depth, K)
    assert pts.shape == (4, 5, 3)
    assert np.isnan(pts[0, 0]).all()
    np.testing.assert_allclose(pts[2, 3, 2], 1.5)
    T = _pose(0.0, 0.0, (0.0, 0.0, 1.0))
    np.testing.assert_allclose(points_base_from_depth(depth, K, T)[2, 3], pts[2, 3] + [0, 0, 1])


@pytest.mark.parametrize(
    "call",
    [
        lambda: invert_transform(np.eye(3)),
        lambda: invert_transform(np.full((4, 4), np.nan)),
        lambda: transform_points(np.eye(4), np.zeros((3, 2))),
        lambda: project_points(np.zeros(3), np.zeros((3, 3)), np.eye(4)),
        lambda: backproject(np.zeros((2, 2)), np.zeros(3), K),
        lambda: depth_to_points_camera(np.zeros(5), K),
    ],
)
def test_bad_input_raises_invalid_input(call) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError):
        call()
