"""SimWorld: holding as the gripper reports it (fingers and force) apart from contacts (scoring)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hammr.sim import MujocoBackend, robot


@pytest.fixture(scope="module")
def backend() -> MujocoBackend:
    b = MujocoBackend(render=False)
    yield b
    b.close()


def _grasp(b: MujocoBackend) -> None:
    cube = b.ground_truth().objects["target"]
    assert b.move_to_position(cube.position + np.array([0.0, 0.0, 0.15]), yaw=cube.yaw).success
    assert b.move_to_position(cube.position, yaw=cube.yaw, speed=0.15).success


def test_closing_on_nothing_is_not_holding(backend: MujocoBackend) -> None:
    backend.load_task("pick_and_lift", seed=5, variation=0)
    assert not backend.get_state().holding  # open
    closed = backend.control_gripper("close")
    assert not closed.holding and closed.opening < 0.002
    assert not backend.get_state().holding


def test_a_grasp_is_reported_from_fingers_and_force(backend: MujocoBackend) -> None:
    backend.load_task("pick_and_lift", seed=5, variation=0)
    _grasp(backend)
    grip = backend.control_gripper("close")
    world = backend.world
    assert grip.holding and world.gripper_force() > 5.0
    assert world.holding_anything()  # the contacts (scoring) agree here
    lifted = backend.move_to_position(backend.get_state().tool_position + np.array([0.0, 0.0, 0.1]))
    assert lifted.success and backend.get_state().holding
    opened = backend.control_gripper("open")
    assert not opened.holding and not backend.get_state().holding


def test_the_report_reads_no_contacts(backend: MujocoBackend) -> None:
    """Fingers held apart with the actuator pushing read as holding though nothing touches
    them, and fingers on an object with the actuator slack read as not holding."""
    backend.load_task("pick_and_lift", seed=5, variation=0)
    world, model, data = backend.world, backend.model, backend.data
    qadr = [model.joint(j).qposadr[0] for j in robot.FINGER_JOINTS]
    grip = model.actuator(robot.GRIPPER_ACTUATOR).id
    data.qpos[qadr] = 0.02  # 4 cm apart in mid air
    data.ctrl[grip] = robot.GRIPPER_CLOSED
    mujoco.mj_forward(model, data)
    assert world.fingers_holding() and not world.holding_anything()
    data.ctrl[grip] = 0.0199  # commanded (just) closed, but the fingers are already there
    mujoco.mj_forward(model, data)
    assert world.gripper_force() < 1.0 and not world.fingers_holding()


def test_state_time_is_the_simulated_clock(backend: MujocoBackend) -> None:
    backend.load_task("pick_and_lift", seed=5, variation=0)
    before = backend.get_state().time
    backend.wait(0.2)
    after = backend.get_state().time
    assert after == pytest.approx(before + 0.2, abs=1e-6)
    assert after == pytest.approx(float(backend.data.time))
