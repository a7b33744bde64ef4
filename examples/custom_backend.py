"""Plug your own robot in: anything that speaks the RobotBackend protocol can be driven.

    python examples/custom_backend.py

Here a thin wrapper adds a site-specific safety fence and a motion log around another backend
(the simulated Panda stands in for your robot). A real integration implements the same seven
methods and the tip_offset property over its own driver; positions are in the robot base frame,
metres, and the gripper takes exactly "open" or "close".
"""

from __future__ import annotations

import numpy as np

from hammr import RobotBackend, WorkspaceError
from hammr.approval import always_approve
from hammr.pipeline import run
from hammr.sim import MujocoBackend


class FencedBackend:
    """Forwards to ``inner``, refusing tool targets outside an x/y/z fence (base frame, m)."""

    def __init__(self, inner: RobotBackend, low, high) -> None:
        self.inner, self.low, self.high = inner, np.asarray(low), np.asarray(high)
        self.log: list[str] = []

    @property
    def protocol_version(self) -> int:
        return self.inner.protocol_version

    @property
    def gripper(self):
        return self.inner.gripper

    @property
    def capabilities(self):
        return self.inner.capabilities

    def task_variations(self, name):
        return self.inner.task_variations(name)

    def reachable(self, position, *, yaw=None, approach=None):
        return self.inner.reachable(position, yaw=yaw, approach=approach)

    def stop(self) -> None:
        self.inner.stop()

    def load_task(self, name, *, seed=None, variation=None):
        return self.inner.load_task(name, seed=seed, variation=variation)

    def cameras(self):
        return self.inner.cameras()

    def get_camera_observation(self, camera):
        return self.inner.get_camera_observation(camera)

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):
        p = np.asarray(position, dtype=float)
        if np.any(p < self.low) or np.any(p > self.high):
            raise WorkspaceError(
                f"{p.round(3)} m is outside the cell's fence {self.low}..{self.high}"
            )
        self.log.append(f"move {p.round(3)}")
        return self.inner.move_to_position(p, yaw=yaw, speed=speed, approach=approach)

    def control_gripper(self, action):
        self.log.append(f"gripper {action}")
        return self.inner.control_gripper(action)

    def get_state(self):
        return self.inner.get_state()


simulator = MujocoBackend()
robot = FencedBackend(simulator, low=(0.15, -0.45, 0.0), high=(0.75, 0.45, 0.45))
assert isinstance(robot, RobotBackend)  # the protocol is runtime-checkable
# Variation 0 of reach_target has the red target (see get_task("reach_target").parameters(0)).
# The simulator's scorer judges the episode; the agents never see it.
result = run(
    "reach the red target",
    approve=always_approve,
    backend=robot,
    scorer=simulator.scorer,
    seed=4,
    variation=0,
)
print("\n".join(robot.log))
print(result.summary())
