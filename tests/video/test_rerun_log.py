"""Rerun recordings: the cameras streamed at a chosen rate of simulated time while the arm moves."""

from __future__ import annotations

import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from hammr.agents import SceneEstimate, SensingAgent, StepOutcome
from hammr.backend import Observation, RobotState
from hammr.errors import BackendError, InvalidInputError
from hammr.perception.ground import Object3D
from hammr.plan import Primitive
from hammr.progress import EventKind, RunEvent
from hammr.sim import MujocoBackend
from hammr.sim.oracle import solve

pytest.importorskip("rerun")

from hammr.video.rerun_log import RerunRecording


def _rows(path: Path) -> Counter[str]:
    """Rows logged per entity path of the ``.rrd`` file at ``path``."""
    printed = subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "print", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    rows: Counter[str] = Counter()
    for count, entity in re.findall(r"with (\d+) rows \(.*?\) - (\S+) - data columns", printed):
        rows[entity] += int(count)
    return rows


def _record(
    tmp_path: Path, fps: float, fail_after: int | None = None
) -> tuple[Counter[str], float, int]:
    """An oracle episode recorded from its first look on; (rows, simulated s, frames asked)."""
    backend = MujocoBackend(width=64, height=48)
    asked = 0
    try:
        backend.load_task("reach_target", seed=0, variation=0)
        observe = backend.get_camera_observation

        def counted(camera: str = "front") -> Observation:
            nonlocal asked
            asked += 1
            if fail_after is not None and asked > fail_after:
                raise BackendError("the camera went away")
            return observe(camera)

        backend.get_camera_observation = counted  # type: ignore[method-assign]
        recording = RerunRecording(backend, tmp_path / "r.rrd", fps=fps)
        try:
            sensed = SensingAgent(backend).capture()
            recording.on_event(RunEvent(EventKind.STAGE_FINISHED, "sensing", 0.1, sensed=sensed))
            cube = Object3D(
                "red cube", np.array([0.5, 0.0, 0.025]), 0.05, 0.3, np.full(3, 0.05), 0.9, "red", ()
            )
            scene = SceneEstimate({"red cube": (cube,)})
            recording.on_event(RunEvent(EventKind.STAGE_FINISHED, "perception", 0.2, scene=scene))
            start = backend.data.time
            solve(backend)
            seconds = backend.data.time - start
        finally:
            recording.close()
        assert backend.controller.tick_callbacks == []  # detached
    finally:
        backend.close()
    return _rows(tmp_path / "r.rrd"), seconds, asked


def test_the_cameras_are_streamed_at_the_chosen_rate_of_simulated_time(tmp_path: Path) -> None:
    rows, seconds, asked = _record(tmp_path, fps=4)
    cameras = ("front", "overhead", "wrist")
    expected = 1 + seconds * 4  # the look, then one frame every 0.25 simulated seconds
    assert seconds > 1.0
    for camera in cameras:
        frames = rows[f"/world/cameras/{camera}/rgb"]
        assert abs(frames - expected) <= 2, (camera, frames, expected)
        assert rows[f"/world/points/{camera}"] == frames  # the cloud moves with the image
        # and the 2D boxes with the (wrist) camera: projected anew for every frame
        assert rows[f"/world/cameras/{camera}/detections"] == frames
    # every frame came through the protocol: the look's and the streamed ones
    assert asked == sum(rows[f"/world/cameras/{c}/rgb"] for c in cameras)
    assert rows["/world/tool"] > rows["/world/cameras/front/rgb"]  # the tool at its own rate


def test_a_rate_of_zero_logs_the_looks_only(tmp_path: Path) -> None:
    rows, _seconds, asked = _record(tmp_path, fps=0)
    assert rows["/world/cameras/front/rgb"] == 1 and asked == 3


def test_a_camera_failing_mid_motion_ends_the_stream_not_the_motion(tmp_path: Path) -> None:
    rows, seconds, asked = _record(tmp_path, fps=4, fail_after=5)
    assert seconds > 1.0  # the oracle's motion ran to its end
    assert asked == 6  # the failing frame was the last one asked for
    assert rows["/world/cameras/front/rgb"] == 2 and rows["/world/cameras/wrist/rgb"] == 1
    assert rows["/plan"] >= 1  # the failure is in the recording, as a warning


@pytest.mark.parametrize("fps", [-1, float("nan"), float("inf"), 31, True, "2"])
def test_a_bad_rate_is_refused(tmp_path: Path, fps: object) -> None:
    backend = MujocoBackend(width=32, height=32)
    try:
        with pytest.raises(InvalidInputError, match="frames per simulated second"):
            RerunRecording(backend, tmp_path / "x.rrd", fps=fps)  # type: ignore[arg-type]
    finally:
        backend.close()
    assert not (tmp_path / "x.rrd").exists()


class _NoClock:
    """A robot seen through the protocol alone: no simulated clock to stream by."""

    def __init__(self, backend: MujocoBackend) -> None:
        self._backend = backend

    def cameras(self) -> tuple[str, ...]:
        return self._backend.cameras()

    def get_camera_observation(self, camera: str = "front") -> Observation:
        return self._backend.get_camera_observation(camera)

    def get_state(self) -> RobotState:
        return self._backend.get_state()


@pytest.mark.parametrize(("fps", "frames"), [(2, 1 + 3), (0, 1)])
def test_without_a_simulated_clock_the_cameras_are_logged_at_each_step(
    tmp_path: Path, fps: int, frames: int
) -> None:
    backend = MujocoBackend(width=64, height=48)
    try:
        backend.load_task("reach_target", seed=0, variation=0)
        robot = _NoClock(backend)
        recording = RerunRecording(robot, tmp_path / "r.rrd", fps=fps)  # type: ignore[arg-type]
        try:
            sensed = SensingAgent(robot).capture()  # type: ignore[arg-type]
            recording.on_event(RunEvent(EventKind.STAGE_FINISHED, "sensing", 0.1, sensed=sensed))
            for index in (1, 2, 3):
                done = StepOutcome(index, Primitive.OPEN_GRIPPER, None, True, "open")
                recording.on_event(RunEvent(EventKind.STEP_FINISHED, "motion", 1.0, outcome=done))
        finally:
            recording.close()
    finally:
        backend.close()
    rows = _rows(tmp_path / "r.rrd")
    assert rows["/world/cameras/wrist/rgb"] == frames and rows["/world/tool"] == 3
