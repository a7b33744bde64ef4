"""Recording a simulated episode as it runs: cameras side by side, one frame per period."""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import pytest

from hammr.errors import InvalidInputError
from hammr.sim import MujocoBackend
from hammr.sim.oracle import solve
from hammr.video import EpisodeVideo


def test_an_oracle_episode_is_recorded_frame_by_frame(tmp_path: Path) -> None:
    backend = MujocoBackend(width=64, height=48)
    try:
        backend.load_task("reach_target", seed=0, variation=0)
        start = backend.data.time
        video = EpisodeVideo(backend, tmp_path / "r.mp4", cameras=("front", "wrist"), fps=10)
        with video:
            video.start()
            solve(backend)
            seconds = backend.data.time - start
        assert video.backend.controller.tick_callbacks == []  # detached
    finally:
        backend.close()
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "r.mp4"))
    meta = next(reader)
    count = sum(1 for _ in reader)
    assert meta["size"] == (128, 48)  # two cameras side by side
    assert count == video.frames and abs(count - (1 + seconds * 10)) <= 2


def test_unknown_cameras_are_refused(tmp_path: Path) -> None:
    backend = MujocoBackend(width=32, height=32)
    try:
        backend.load_task("reach_target", seed=0)
        with pytest.raises(InvalidInputError):
            EpisodeVideo(backend, tmp_path / "x.mp4", cameras=("left_eye",))
    finally:
        backend.close()
