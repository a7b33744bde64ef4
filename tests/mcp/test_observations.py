"""Observation files: the arrays come back as they were; points the depth does not explain
are sent, not recomputed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hammr.backend import Observation
from hammr.errors import InvalidInputError
from hammr.mcp.observations import ObservationStore, derived_points, load_arrays, summarize


def frame() -> Observation:
    h, w = 6, 8
    K = np.array([[10.0, 0.0, (w - 1) / 2], [0.0, 10.0, (h - 1) / 2], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]  # looking along base +x
    T[:3, 3] = [0.1, 0.2, 0.5]
    depth = np.full((h, w), 1.5, np.float32)
    depth[0, 0] = 0.0
    rgb = np.arange(h * w * 3, dtype=np.uint8).reshape(h, w, 3)
    mask = np.zeros((h, w), bool)
    mask[2, 3] = True
    return Observation("front", rgb, depth, derived_points(depth, K, T), K, T, mask)


def read_back(store: ObservationStore, obs: Observation) -> Observation:
    uri, path = store.save(obs)
    assert path.is_file()
    return load_arrays(store.read(uri.rsplit("/", 1)[1]), obs.camera)


def test_arrays_round_trip_and_points_follow_the_protocol(tmp_path):
    store = ObservationStore(tmp_path, keep=2)
    obs = frame()
    back = read_back(store, obs)
    assert np.array_equal(back.rgb, obs.rgb) and np.array_equal(back.depth, obs.depth)
    assert np.array_equal(back.robot_mask, obs.robot_mask)
    assert np.isnan(back.points[0, 0]).all()
    centre = back.points[2, 3]  # about 1.5 m ahead of the camera, along base +x
    assert centre[0] == pytest.approx(1.6, abs=0.2) and back.points.dtype == np.float32

    own = obs.points.copy()
    own[1, 1] += 0.01  # a backend whose point source is not its depth image
    sent = read_back(store, replace(obs, points=own))
    assert np.array_equal(sent.points, own, equal_nan=True)

    assert summarize(obs)["valid_depth_fraction"] == pytest.approx(47 / 48, abs=1e-3)
    for _ in range(2):
        store.save(obs)
    assert len(list(tmp_path.iterdir())) == 2  # only the newest are kept
    with pytest.raises(InvalidInputError, match="newest"):
        store.read("front-000000")
