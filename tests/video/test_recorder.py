"""Recording a simulated episode as it runs: cameras side by side, one frame per period."""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from hammr.agents import SceneEstimate
from hammr.errors import InvalidInputError
from hammr.perception.ground import Object3D
from hammr.progress import EventKind, RunEvent
from hammr.sim import MujocoBackend
from hammr.sim.oracle import solve
from hammr.video import EpisodeVideo, detections_of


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


def _cube(x: float, confidence: float) -> Object3D:
    return Object3D(
        "red cube", np.array([x, 0.0, 0.025]), 0.05, 0.3, np.full(3, 0.05), confidence, "red", ()
    )


def test_boxes_are_named_as_in_the_grounded_plan_and_say_when_they_were_seen(
    tmp_path: Path,
) -> None:
    # A lifted cube's box stays where the cube was seen: the label says so, and when (the
    # simulated time the footer shows), under the key the approver's table gives it.
    backend = MujocoBackend(width=64, height=48)
    try:
        backend.load_task("reach_target", seed=0, variation=0)
        with EpisodeVideo(backend, tmp_path / "s.mp4", fps=10) as video:
            video.start()
            backend.wait(0.3)
            seen = backend.data.time
            scene = SceneEstimate({"red cube": (_cube(0.5, 0.91), _cube(0.6, 0.83))})
            video.on_event(RunEvent(EventKind.STAGE_FINISHED, "perception", 0.4, scene=scene))
            backend.wait(0.4)
            labels = [d.label for d in video.notes.detections]
    finally:
        backend.close()
    assert labels == [
        f"red cube#1 0.91, seen at {seen:.2f} s",
        f"red cube#2 0.83, seen at {seen:.2f} s",
    ]
    assert [d.label for d in detections_of(scene)] == ["red cube#1 0.91", "red cube#2 0.83"]
