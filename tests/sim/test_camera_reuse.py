"""One renderer across episodes: a new layout renders exactly as a fresh renderer would."""

from __future__ import annotations

import numpy as np

from hammr.sim import MujocoBackend
from hammr.sim.cameras import CameraRig


def test_the_renderer_is_reused_and_renders_what_a_fresh_one_does() -> None:
    backend = MujocoBackend(width=64, height=48)
    try:
        backend.load_task("pick_and_lift", seed=0)
        backend.get_camera_observation("front")
        first = backend.camera_rig._renderer
        backend.load_task("stack_blocks", seed=1)
        observed = backend.get_camera_observation("front")
        assert backend.camera_rig._renderer is first
        fresh = CameraRig(backend.model, 64, 48)
        try:
            expected = fresh.observe("front", backend.data)
        finally:
            fresh.close()
        assert np.array_equal(observed.rgb, expected.rgb)
        assert np.array_equal(observed.depth, expected.depth)
    finally:
        backend.close()


def test_a_rig_of_another_size_is_not_adopted() -> None:
    backend = MujocoBackend(width=64, height=48)
    try:
        backend.load_task("reach_target", seed=0)
        backend.get_camera_observation("front")
        other = CameraRig(backend.model, 32, 24)
        assert not other.adopt(backend.camera_rig)
        other.close()
    finally:
        backend.close()
