"""The support plane: fitted once per frame, the robot's pixels left out, bad masks refused."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import ABOVE, TABLE, Box, Scene, render

from hammr.colors import COLORS
from hammr.errors import InvalidInputError
from hammr.perception.plane import fit_support_plane


def test_the_plane_is_fitted_once_per_observation_and_mask() -> None:
    scene = Scene([TABLE, Box((0.45, 0.0, 0.025), (0.05, 0.05, 0.05), COLORS["red"])])
    obs = render(scene, ABOVE)
    first = fit_support_plane(obs)
    assert fit_support_plane(obs) is first
    assert first.z == pytest.approx(0.0, abs=1e-6)
    # leaving pixels out is another fit, and the same mask again is that fit again
    mask = np.zeros(obs.rgb.shape[:2], dtype=bool)
    mask[:, : mask.shape[1] // 2] = True
    half = fit_support_plane(obs, exclude=mask)
    assert half is not first
    assert fit_support_plane(obs, exclude=mask.copy()) is half
    assert half.area < first.area
    with pytest.raises(ValueError):
        first.normal[0] = 1.0  # shared by every caller: read-only


def test_a_mask_of_another_shape_is_refused() -> None:
    obs = render(Scene([TABLE]), ABOVE)
    with pytest.raises(InvalidInputError):
        fit_support_plane(obs, exclude=np.zeros((3, 3), dtype=bool))


def test_inliers_are_counted_as_over_every_distance_at_once() -> None:
    from hammr.perception.plane import _INLIER, _inlier_counts

    rng = np.random.default_rng(5)
    points = rng.uniform(-0.5, 0.5, (4001, 3)) * np.array([1.0, 1.0, 0.02])
    normals = rng.normal(size=(203, 3)) * np.array([0.05, 0.05, 1.0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = rng.uniform(-0.01, 0.01, 203)
    distances = np.abs(points @ normals.T + offsets)
    expected = np.count_nonzero(distances < _INLIER, axis=0)
    assert np.array_equal(_inlier_counts(points, normals, offsets), expected)
    assert expected.min() < expected.max()  # some planes fit better than others


def test_inliers_are_counted_exactly_with_few_planes_and_many_points() -> None:
    from hammr.perception.plane import _INLIER, _inlier_counts

    rng = np.random.default_rng(6)
    points = rng.uniform(-0.5, 0.5, (150_000, 3)) * np.array([1.0, 1.0, 0.004])
    normals = np.array([[0.0, 0.0, 1.0], [0.01, 0.0, 1.0]])  # a band of over 65535 points
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.array([0.0, 0.003])
    expected = np.count_nonzero(np.abs(points @ normals.T + offsets) < _INLIER, axis=0)
    assert expected.max() > np.iinfo(np.uint16).max
    assert np.array_equal(_inlier_counts(points, normals, offsets), expected)


def test_thinning_keeps_each_voxels_first_point_in_the_voxels_order() -> None:
    from hammr.perception.plane import _VOXEL, _voxel_thin

    rng = np.random.default_rng(7)
    # rows of a depth image: neighbours often share a voxel, and voxels recur further on
    points = np.repeat(rng.uniform(-0.3, 0.3, (3000, 3)), rng.integers(1, 4, 3000), axis=0)
    points += rng.normal(0.0, 0.002, points.shape)
    keys = np.floor(points / _VOXEL).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, first = np.unique(flat, return_index=True)  # the first of each voxel, by voxel key
    thin = _voxel_thin(points)
    assert thin.shape[0] < points.shape[0]
    assert np.array_equal(thin, points[first])
