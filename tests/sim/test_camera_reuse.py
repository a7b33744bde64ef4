"""One renderer across episodes: a new layout renders exactly as a fresh renderer would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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


def test_a_backend_left_open_at_exit_prints_nothing(tmp_path: Path) -> None:
    """A script that renders and ends without closing its backend exits quietly: the
    renderer's clean-up at interpreter exit raises nothing that Python would print."""
    script = tmp_path / "left_open.py"
    script.write_text(
        "from hammr.sim import MujocoBackend\n"
        "backend = MujocoBackend(width=64, height=48)\n"
        "backend.load_task('pick_and_lift', seed=0)\n"
        "backend.get_camera_observation('front')\n"
    )
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    assert "Exception ignored" not in done.stderr, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
