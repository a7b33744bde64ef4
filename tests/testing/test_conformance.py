"""The conformance kit: the simulator and the fake conform, a broken backend is named and shamed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from fake_backend import FakeBackend

from hammr.backend import Capabilities, GripperResult, MoveResult, Observation
from hammr.testing import Report, assert_conforms, check_backend


def test_the_simulator_conforms() -> None:
    from hammr.sim import MujocoBackend

    sim = MujocoBackend(width=64, height=48)
    try:
        report = assert_conforms(sim, task="pick_and_lift")
    finally:
        sim.close()
    names = [c.name for c in report.checks]
    for camera in sim.cameras():
        assert f"camera {camera}: points match depth and K (pixel centres at integers)" in names
    assert "holding false after closing on nothing" in names
    seen = [c for c in report.checks if "robot seen near" in c.name]
    assert len(seen) == len(sim.cameras()) and all(c.passed for c in seen)  # masks given
    assert len(report.checks) > 30 and report.ok


@pytest.mark.parametrize("caps", [Capabilities(), Capabilities(yaw_range=None)])
def test_the_fake_conforms(caps: Capabilities) -> None:
    report = check_backend(FakeBackend(capabilities=caps), task="pick_and_lift")
    assert report.ok, str(report)
    fixed = any("fixed wrist" in c.name for c in report.checks)
    assert fixed is (caps.yaw_range is None)


class BrokenBackend(FakeBackend):
    """Four classic mistakes: points made with the principal point at W/2, H/2 while K says
    (W-1)/2; NaN targets quietly reported as failed moves; any word but "open" closes; holding
    is the command, not a measurement."""

    def get_camera_observation(self, camera: str = "front") -> Observation:
        obs = super().get_camera_observation(camera)
        h, w = obs.depth.shape
        k = obs.intrinsics.copy()
        k[0, 2], k[1, 2] = w / 2, h / 2
        v, u = np.mgrid[0:h, 0:w]
        rays = np.stack([(u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1], np.ones((h, w))], -1)
        t = obs.T_base_camera
        points = (rays * obs.depth[..., None]) @ t[:3, :3].T + t[:3, 3]
        return replace(obs, points=points.astype(np.float32))  # K still says (W-1)/2

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):
        if not np.all(np.isfinite(np.asarray(position, dtype=float))):
            return MoveResult(False, self.position.copy(), float("nan"), 0, 0.0, "bad target")
        return super().move_to_position(position, yaw=yaw, speed=speed, approach=approach)

    def control_gripper(self, action):
        self.closed = action != "open"
        self.grasped = self.closed  # the command, not a measurement
        return GripperResult("open" if action == "open" else "close", 0.0, self.closed)


def test_a_broken_backend_gets_a_failing_report() -> None:
    report = check_backend(BrokenBackend(), task="pick_and_lift")
    assert isinstance(report, Report) and not report.ok
    failed = {c.name: c.detail for c in report.failures}
    consistency = "camera front: points match depth and K (pixel centres at integers)"
    assert "W/2, H/2" in failed[consistency]
    assert "InvalidInputError" in failed["refused, state unchanged: move to NaN"]
    assert "refused, state unchanged: gripper word 'release'" in failed
    assert "not the command" in failed["holding false after closing on nothing"]
    # What it got right passes: the frames are rigid, an unknown camera is refused.
    passed = {c.name for c in report.checks if c.passed}
    assert "camera front: T_base_camera is rigid" in passed and "unknown camera refused" in passed
    text = str(report)
    assert text.startswith("BrokenBackend on 'pick_and_lift': ") and "FAIL" in text
    with pytest.raises(AssertionError, match="checks failed"):
        assert_conforms(BrokenBackend(), task="pick_and_lift")


def test_no_backend_at_all_is_one_failed_check() -> None:
    report = check_backend(object(), task="pick_and_lift")
    assert not report.ok and report.checks[0].name == "is a RobotBackend"
    assert "not a robot backend" in report.checks[0].detail


def test_points_in_another_frame_than_the_state_are_caught() -> None:
    """Camera pose and points both 0.4 m off along the view, the tool where it is: the camera is
    self-consistent, only the tool check can tell."""
    from hammr.sim import MujocoBackend

    class ShiftedCamera(MujocoBackend):
        def get_camera_observation(self, camera: str = "front") -> Observation:
            obs = super().get_camera_observation(camera)
            shift = 0.4 * obs.T_base_camera[:3, 2]
            pose = obs.T_base_camera.copy()
            pose[:3, 3] += shift
            return replace(obs, points=(obs.points + shift).astype(np.float32), T_base_camera=pose)

    sim = ShiftedCamera(width=64, height=48)
    try:
        report = check_backend(sim, task="pick_and_lift", cameras=["front"])
    finally:
        sim.close()
    failed = {c.name: c.detail for c in report.failures}
    assert list(failed) == ["camera front: robot seen near the reported tool position"]
    assert "same base frame" in failed["camera front: robot seen near the reported tool position"]
