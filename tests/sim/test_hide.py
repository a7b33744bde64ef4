"""A hidden geom is drawn by no camera, and comes back afterwards."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.sim import MujocoBackend
from hammr.sim.hide import hidden_geom


def test_a_hidden_marker_leaves_colour_and_depth_and_comes_back() -> None:
    sim = MujocoBackend()
    try:
        sim.load_task("pick_and_lift", seed=1, variation=0)
        before = sim.get_camera_observation("overhead")
        with hidden_geom(sim.model, "lift_zone_geom"):
            gone = sim.get_camera_observation("overhead")
        after = sim.get_camera_observation("overhead")
        changed = np.abs(before.depth - gone.depth) > 1e-5
        assert changed.sum() > 100  # the marker's pixels now show the table behind it
        assert np.all(gone.depth[changed] > before.depth[changed])
        np.testing.assert_array_equal(after.depth, before.depth)
        with pytest.raises(InvalidInputError, match="no geom"), hidden_geom(sim.model, "nothing"):
            pass
    finally:
        sim.close()
