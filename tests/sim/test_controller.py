"""The arm controller: min-jerk paths, tool orientation, reaching across the workspace."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hammr.sim import robot, scene
from hammr.sim.controller import ArmController, min_jerk, nearest_yaw, tool_rotation, tool_yaw
from hammr.sim.workspace import DEFAULT_WORKSPACE

BASE = scene.ROBOT_BASE_POS


@pytest.fixture(scope="module")
def arm() -> ArmController:
    model = scene.build_model(None, scene_dressing=False)
    controller = ArmController(model, mujoco.MjData(model))
    controller.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    return controller


def test_min_jerk_profile() -> None:
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0
    assert min_jerk(0.5) == pytest.approx(0.5)
    assert min_jerk(-1.0) == 0.0 and min_jerk(2.0) == 1.0
    taus = np.linspace(0.0, 1.0, 2001)
    s = np.array([min_jerk(t) for t in taus])
    rate = np.diff(s) / np.diff(taus)
    assert np.all(rate >= 0.0)
    assert rate.max() == pytest.approx(1.875, abs=1e-3)
    assert rate[0] < 1e-3 and rate[-1] < 1e-3  # starts and ends at rest


@pytest.mark.parametrize("yaw", [-3.0, -1.0, 0.0, 0.7, 2.5])
def test_tool_rotation_points_down_with_yaw(yaw: float) -> None:
    R = tool_rotation(yaw)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0])
    np.testing.assert_allclose(R[:, 1], [math.cos(yaw), math.sin(yaw), 0.0])
    assert tool_yaw(R) == pytest.approx(yaw)


def test_nearest_yaw_uses_the_gripper_symmetry() -> None:
    assert nearest_yaw(0.1, 0.0, 0.0) == pytest.approx(0.1)
    assert nearest_yaw(0.1 + math.pi, 0.0, 0.0) == pytest.approx(0.1)
    assert nearest_yaw(3.0, 0.0, 0.0) == pytest.approx(3.0 - math.pi)
    # joint 7 near its lower limit: a yaw increase turns joint 7 down, so the other side wins
    lower7 = robot.JOINT_LOWER[6]
    assert nearest_yaw(1.2, 0.0, lower7 + 0.5) == pytest.approx(1.2 - math.pi)


def test_home_posture_points_down(arm: ArmController) -> None:
    arm.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    p = arm.tcp_position() - BASE
    assert p[0] == pytest.approx(0.554, abs=0.01) and p[2] == pytest.approx(0.521, abs=0.01)
    np.testing.assert_allclose(arm.tcp_rotation()[:, 2], [0, 0, -1], atol=1e-3)
    assert tool_yaw(arm.tcp_rotation()) == pytest.approx(0.0, abs=1e-3)


TARGETS = [
    # (base-frame position m, yaw rad): centre, table-height corners, high corners
    ((0.40, 0.00, 0.20), 0.0),
    ((0.25, -0.30, 0.02), 1.0),
    ((0.62, 0.32, 0.02), -1.2),
    ((0.60, -0.30, 0.45), 2.0),
    ((0.22, 0.32, 0.45), -2.5),
    ((0.70, 0.00, 0.05), 0.3),
    ((0.40, 0.45, 0.05), 1.5),
    ((0.35, -0.10, 0.60), -0.6),
]


def test_reaches_targets_within_2mm_without_exceeding_joint_limits(arm: ArmController) -> None:
    arm.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    lowest = np.full(7, np.inf)
    highest = np.full(7, -np.inf)

    def record() -> None:
        nonlocal lowest, highest
        lowest = np.minimum(lowest, arm.arm_q)
        highest = np.maximum(highest, arm.arm_q)

    arm.tick_callbacks.append(record)
    try:
        for position, yaw in TARGETS:
            assert DEFAULT_WORKSPACE.contains(np.array(position))
            goal = nearest_yaw(yaw, tool_yaw(arm.tcp_rotation()), arm.arm_q[6])
            outcome = arm.move_linear(np.array(position) + BASE, goal, 0.5)
            assert outcome.reached, (position, outcome.reason)
            assert outcome.error <= 0.002
            np.testing.assert_allclose(arm.tcp_position() - BASE, position, atol=0.002)
            R = arm.tcp_rotation()
            assert R[2, 2] < -math.cos(math.radians(1.0))  # tool within 1 degree of down
            yaw_error = (tool_yaw(R) - yaw + math.pi / 2) % math.pi - math.pi / 2
            assert abs(yaw_error) < math.radians(1.0)
    finally:
        arm.tick_callbacks.remove(record)
    assert np.all(lowest >= robot.JOINT_LOWER) and np.all(highest <= robot.JOINT_UPPER)


def test_path_is_a_straight_line(arm: ArmController) -> None:
    arm.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    start = arm.tcp_position()
    end = BASE + np.array([0.35, 0.30, 0.10])
    direction = (end - start) / np.linalg.norm(end - start)
    deviations: list[float] = []
    speeds: list[float] = []
    last = [start]

    def record() -> None:
        p = arm.tcp_position()
        offset = p - start
        deviations.append(float(np.linalg.norm(offset - offset.dot(direction) * direction)))
        speeds.append(float(np.linalg.norm(p - last[0])) / arm.settings.control_dt)
        last[0] = p

    arm.tick_callbacks.append(record)
    try:
        outcome = arm.move_linear(end, 0.0, 0.3)
    finally:
        arm.tick_callbacks.remove(record)
    assert outcome.reached
    assert max(deviations) < 0.005
    assert max(speeds) < 0.3 * 1.1  # the commanded peak speed, with servo lag


def test_collision_avoidance_keeps_fingers_off_the_table(arm: ArmController) -> None:
    arm.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    model, data = arm.model, arm.data
    pads = [model.geom(g).id for g in robot.HAND_COLLISION_GEOMS]
    lowest = [np.inf]

    def record() -> None:
        for g in pads:
            # lowest point of the (axis-aligned in the hand frame) box geoms
            half = model.geom_size[g]
            R = data.geom_xmat[g].reshape(3, 3)
            extent = np.abs(R[2]) @ half
            lowest[0] = min(lowest[0], data.geom_xpos[g][2] - extent)

    arm.tick_callbacks.append(record)
    try:
        outcome = arm.move_linear(BASE + np.array([0.5, 0.1, -0.01]), 0.0, 0.3)
    finally:
        arm.tick_callbacks.remove(record)
    assert not outcome.reached
    assert outcome.reason is not None and "cannot reach" in outcome.reason
    assert lowest[0] > scene.TABLE_HEIGHT


@pytest.mark.parametrize(
    ("approach", "yaw"),
    [((0.0, 0.0, -1.0), 0.3), ((0.5, 0.0, -math.sqrt(0.75)), 0.0), ((0.0, -0.6, -0.8), 1.0)],
)
def test_tool_frame_convention(approach: tuple[float, float, float], yaw: float) -> None:
    from hammr.sim.controller import site_to_tool, tilt_of, tool_frame

    a = np.array(approach)
    frame = tool_frame(yaw, a)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    np.testing.assert_allclose(frame[:, 2], a)
    # the finger-opening axis is perpendicular to the approach, its horizontal part along yaw
    d = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    h = frame[:2, 0] / np.linalg.norm(frame[:2, 0])
    np.testing.assert_allclose(h, d[:2], atol=1e-12)
    assert abs(frame[:, 0] @ a) < 1e-12
    site = tool_rotation(yaw, a)
    np.testing.assert_allclose(site_to_tool(site), frame, atol=1e-12)
    assert tool_yaw(site) == pytest.approx(yaw)
    assert tilt_of(site) == pytest.approx(math.acos(-a[2]))
    with pytest.raises(ValueError):
        tool_frame(0.0, np.array([0.0, 1.0, 0.0]))  # horizontal
    with pytest.raises(ValueError):
        tool_frame(0.0, np.array([0.0, 0.0, -2.0]))


@pytest.mark.parametrize(
    ("position", "tilt"),
    [((0.84, 0.0, 0.10), 30.0), ((0.16, 0.12, 0.06), -45.0)],
)
def test_tilted_moves_reach_beyond_the_top_down_workspace(
    arm: ArmController, position: tuple[float, float, float], tilt: float
) -> None:
    """At the far edge the approach leans away from the base, near it towards the base."""
    from hammr.sim.controller import tilt_of

    p = np.array(position)
    assert not DEFAULT_WORKSPACE.contains(p)
    radial = np.array([p[0], p[1], 0.0]) / math.hypot(p[0], p[1])
    t = math.radians(tilt)
    approach = radial * math.sin(t) + np.array([0.0, 0.0, -math.cos(t)])
    yaw = math.atan2(radial[1], radial[0]) + math.pi / 2
    arm.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    outcome = arm.move_linear(p + BASE, yaw, 0.3, approach)
    assert outcome.reached, outcome.reason
    R = arm.tcp_rotation()
    np.testing.assert_allclose(R[:, 2], approach, atol=0.02)
    assert tilt_of(R) == pytest.approx(abs(t), abs=0.02)


def test_probe_moves_nothing_and_says_why(arm: ArmController) -> None:
    arm.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
    ik = arm.ik
    before = (ik.arm_q.copy(), np.array(arm.data.qpos), float(arm.data.time))
    from hammr.sim.arm_ik import ArmIK, ControllerSettings

    probe_ik = ArmIK(ControllerSettings())
    ok = probe_ik.probe(
        arm.arm_q, arm.finger_q, BASE + np.array([0.5, 0.0, 0.2]), tool_rotation(0.0)
    )
    far = probe_ik.probe(
        arm.arm_q, arm.finger_q, BASE + np.array([1.1, 0.0, 0.2]), tool_rotation(0.0)
    )
    assert ok.reachable and ok.reason() is None
    assert not far.reachable and "short of the pose" in (far.reason() or "")
    np.testing.assert_array_equal(ik.arm_q, before[0])
    np.testing.assert_array_equal(arm.data.qpos, before[1])
    assert arm.data.time == before[2]


def test_a_move_into_an_obstacle_stops_early_as_blocked() -> None:
    from hammr.sim.tasks.base import Layout

    top = BASE + np.array([0.5, 0.0, 0.06])
    box = (
        f'<body name="post" pos="{top[0]} {top[1]} {top[2] - 0.03}">'
        '<geom type="box" size="0.03 0.03 0.03" condim="4"/></body>'
    )
    model = scene.build_model(Layout(xml=box), scene_dressing=False)
    post = ArmController(model, mujoco.MjData(model))
    post.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_CLOSED)
    post.move_linear(top + np.array([0.0, 0.0, 0.08]), 0.0, 0.3)
    # 3 cm into the post's top: the closed fingertips stop on it
    goal = top + np.array([0.0, 0.0, robot.TIP_OFFSET - 0.03])
    path_time = 1.875 * float(np.linalg.norm(goal - post.tcp_position())) / 0.1
    outcome = post.move_linear(goal, 0.0, 0.1)
    assert not outcome.reached and outcome.blocked, outcome.reason
    assert outcome.sim_time < path_time  # stopped on contact, before the path even ended
    assert outcome.position[2] > top[2] + robot.TIP_OFFSET - 0.01
    assert "blocked" in (outcome.reason or "")
