"""Plug your own robot in: anything that speaks the RobotBackend protocol (version 2) is driven.

    python examples/custom_backend.py

Here a thin wrapper adds a site-specific safety fence and a motion log around another backend
(the simulated Panda stands in for your robot). A real integration implements the same members
over its own driver (docs/backends.md): positions in the robot base frame, metres, radians; the
gripper takes exactly "open" or "close"; bad input raises hammr's typed errors and changes
nothing. The conformance kit checks the result before any task is run.
"""

from __future__ import annotations

import numpy as np

from hammr import InvalidInputError, RobotBackend, WorkspaceError
from hammr.approval import always_approve
from hammr.backend import Reachability
from hammr.pipeline import run
from hammr.sim import MujocoBackend
from hammr.testing import assert_conforms


class FencedBackend:
    """Forwards to ``inner``, refusing tool targets outside an x/y/z fence (base frame, m)."""

    def __init__(self, inner: RobotBackend, low, high) -> None:
        self.inner, self.low, self.high = inner, np.asarray(low), np.asarray(high)
        self.log: list[str] = []

    # What the robot is: declared, never assumed by hammr.
    @property
    def protocol_version(self) -> int:
        return 2

    @property
    def gripper(self):
        return self.inner.gripper  # max opening, finger sizes, tip offset (m)

    @property
    def capabilities(self):
        return self.inner.capabilities  # approach, wrist yaw range, speeds, tolerance

    def task_variations(self, name):
        return self.inner.task_variations(name)

    # The fence: checked before anything reaches the robot.
    def _outside(self, position) -> str | None:
        try:
            p = np.asarray(position, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(f"position must be three numbers, got {position!r}") from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"position must be three finite numbers, got {position!r}")
        if np.any(p < self.low) or np.any(p > self.high):
            return f"{p.round(3)} m is outside the cell's fence {self.low}..{self.high}"
        return None

    def reachable(self, position, *, yaw=None, approach=None):
        outside = self._outside(position)
        if outside is not None:
            return Reachability(False, outside)
        return self.inner.reachable(position, yaw=yaw, approach=approach)

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):
        outside = self._outside(position)
        if outside is not None:
            raise WorkspaceError(outside)
        result = self.inner.move_to_position(position, yaw=yaw, speed=speed, approach=approach)
        self.log.append(f"move {np.round(result.position, 3)}")
        return result

    # Everything else forwards.
    def stop(self) -> None:
        self.inner.stop()

    def load_task(self, name, *, seed=None, variation=None):
        return self.inner.load_task(name, seed=seed, variation=variation)

    def cameras(self):
        return self.inner.cameras()

    def get_camera_observation(self, camera):
        return self.inner.get_camera_observation(camera)

    def control_gripper(self, action):
        result = self.inner.control_gripper(action)
        self.log.append(f"gripper {result.action}, holding: {result.holding}")
        return result

    def get_state(self):
        return self.inner.get_state()


simulator = MujocoBackend()
robot = FencedBackend(simulator, low=(0.15, -0.45, 0.0), high=(0.75, 0.45, 0.45))
assert isinstance(robot, RobotBackend)  # the protocol is runtime-checkable
report = assert_conforms(robot, task="reach_target")  # raises with the report if it does not
print(report.checks[0].name, "... and", len(report.checks) - 1, "more checks passed")
robot.log.clear()

# Variation 0 of reach_target has the red target; run() picks a matching variation itself
# through task_variations() when none is given. The simulator's scorer judges the episode
# apart from the agents, which never see it.
# A target outside the fence would fail its step with the fence's reason (try other seeds).
result = run(
    "reach the red target",
    approve=always_approve,
    backend=robot,
    scorer=simulator.scorer,
    seed=4,
)
print("\n".join(robot.log))
print(result.summary())
