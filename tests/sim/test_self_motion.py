"""Near the base: the elbow's self-motion before a straight line, the joints allowed closer to
their ranges, and reachable() answering what the move that follows does."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.sim import MujocoBackend, robot, scene
from hammr.sim.arm_ik import SELF_MOTION_STEP, ArmIK, ControllerSettings
from hammr.sim.tool_pose import tool_rotation, tool_yaw

# A tilted press near the base (0.17 m from its axis, the tool tilted 30 deg towards it) and
# the arm's posture there, rad: the retract 10 cm up from it stopped 5 mm short with joint 4
# at its limit when the line started from this posture.
PRESS_Q = np.array([0.033, 0.048, 0.041, -3.024, -0.011, 2.601, -0.711])
RETRACT = np.array([0.1687, 0.0130, 0.1298])  # base frame, m
APPROACH = (-0.4985, -0.0385, -0.8660)


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    a = a / np.linalg.norm(a)
    return (float(a[0]), float(a[1]), float(a[2]))


@pytest.fixture()
def backend() -> MujocoBackend:
    b = MujocoBackend(render=False)
    b.load_task("reach_target", seed=0)  # its spheres do not collide
    b.controller.set_posture(PRESS_Q, robot.GRIPPER_OPEN)
    return b


def test_self_motion_path_holds_the_tool_pose_within_the_joint_ranges() -> None:
    ik = ArmIK(ControllerSettings())
    fingers = np.full(2, robot.GRIPPER_OPEN)
    ik.sync(PRESS_Q, fingers)
    start_pos, start_rot = ik.tcp_position(), ik.tcp_rotation()
    for sign in (1.0, -1.0):
        path = ik.self_motion_path(PRESS_Q, fingers, sign, 0.5)
        assert len(path) == 11  # 0.5 rad in 0.05 rad steps, no joint near its range
        assert np.all(path >= robot.JOINT_LOWER) and np.all(path <= robot.JOINT_UPPER)
        steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
        assert np.all(steps > 0.5 * SELF_MOTION_STEP) and np.all(steps < 2 * SELF_MOTION_STEP)
        assert np.sign(path[-1][0] - path[0][0]) == sign  # joint 1 turns the way asked
        for q in path:
            ik.sync(q, fingers)
            assert np.linalg.norm(ik.tcp_position() - start_pos) < 1e-6
            assert np.abs(ik.tcp_rotation() - start_rot).max() < 1e-6


def test_plan_is_deterministic_and_swivels_only_when_the_line_falls_short() -> None:
    ik = ArmIK(ControllerSettings())
    fingers = np.full(2, robot.GRIPPER_OPEN)
    ik.sync(PRESS_Q, fingers)
    rotation = tool_rotation(tool_yaw(ik.tcp_rotation()), np.array(_unit(APPROACH)))
    goal = RETRACT + scene.ROBOT_BASE_POS
    direct = ik.probe(PRESS_Q, fingers, goal, rotation)
    assert not direct.reachable and 4 in direct.joints_at_limit
    first = ik.plan(PRESS_Q, fingers, goal, rotation)
    second = ik.plan(PRESS_Q, fingers, goal, rotation)
    assert first.reachable and second.reachable
    assert first.self_motion is not None and second.self_motion is not None
    np.testing.assert_array_equal(first.self_motion, second.self_motion)
    np.testing.assert_array_equal(first.self_motion[0], PRESS_Q)
    # A line that reaches from the start posture takes no self-motion.
    easy = ik.plan(PRESS_Q, fingers, goal + np.array([0.05, 0.0, -0.05]), rotation)
    assert easy.reachable and easy.self_motion is None


def _track_line(backend: MujocoBackend, goal_base: np.ndarray) -> tuple[list[float], list[float]]:
    """Per control tick: the tool's progress along the straight line from where it is now to
    ``goal_base`` and its distance off that line (m), recorded from now on."""
    controller = backend.controller
    start = controller.tcp_position()
    goal = goal_base + scene.ROBOT_BASE_POS
    axis = (goal - start) / np.linalg.norm(goal - start)
    along: list[float] = []
    off_line: list[float] = []

    def track() -> None:
        d = controller.tcp_position() - start
        along.append(float(d @ axis))
        off_line.append(float(np.linalg.norm(d - (d @ axis) * axis)))

    controller.tick_callbacks.append(track)
    return along, off_line


def test_near_base_retract_swivels_the_elbow_then_follows_the_line(
    backend: MujocoBackend,
) -> None:
    approach = _unit(APPROACH)
    answers = [backend.reachable(RETRACT, approach=approach) for _ in range(2)]
    # From this posture the line alone falls short: reachable() says yes after a swivel, the
    # same each time.
    assert answers[0].reachable and answers[1] == answers[0]
    assert answers[0].assist is not None and "swivelling the elbow" in answers[0].assist
    fingers = backend.controller.finger_q
    rotation = backend.controller.tcp_rotation()
    rotation = tool_rotation(tool_yaw(rotation), np.array(approach))
    plain = backend._reach.ik.probe(PRESS_Q, fingers, RETRACT + scene.ROBOT_BASE_POS, rotation)
    assert not plain.reachable and 4 in plain.joints_at_limit

    along, off_line = _track_line(backend, RETRACT)
    result = backend.move_to_position(RETRACT, approach=approach)
    assert result.success, result.reason
    assert np.linalg.norm(result.position - RETRACT) <= backend.capabilities.position_tolerance
    # The elbow swivels first with the tool held still (0.5 s and more of ticks before the
    # tool sets off), then the tool follows its line; near the base the servos' lag takes it
    # up to about a centimetre off the line at the line's peak speed, as a line from a
    # posture that needs no swivel does.
    still = [off for a, off in zip(along, off_line, strict=True) if abs(a) < 5e-4]
    assert len(still) > 50 and max(still) < 5e-4
    assert max(off_line) < 0.015
    state = backend.get_state()
    assert np.degrees(np.arccos(-state.tool_rotation[2, 2])) == pytest.approx(30.0, abs=1.0)


def test_a_near_base_move_reachable_says_yes_to_goes_without_a_swivel(
    backend: MujocoBackend,
) -> None:
    approach = _unit(APPROACH)
    goal = RETRACT + np.array([0.05, 0.0, -0.05])
    answer = backend.reachable(goal, approach=approach)
    assert answer.reachable and answer.assist is None
    along, _ = _track_line(backend, goal)
    result = backend.move_to_position(goal, approach=approach)
    assert result.success, result.reason
    # The tool set off at once (no swivel first): few ticks before it left its start.
    assert sum(abs(a) < 5e-4 for a in along) < 20


# A grasp 0.18 m from the base axis, the tool tilted 22 deg, and the arm's posture there, rad:
# the lift 10 cm straight up stopped 3.7 mm short with joints 2 and 4 at their margins, and no
# posture along the self-motion reaches; with the joints allowed closer to their ranges it does.
GRASP_Q = np.array([-0.91863, -0.80534, 1.93868, -3.03374, 1.29883, 2.32455, -0.47969])
LIFT = np.array([0.17597, 0.02925, 0.13530])  # base frame, m
LIFT_APPROACH = (-0.24079, -0.28697, -0.92718)
LIFT_YAW = 2.44346


def test_near_base_lift_goes_with_the_joints_closer_to_their_ranges() -> None:
    b = MujocoBackend(render=False)
    b.load_task("reach_target", seed=0)
    b.controller.set_posture(GRASP_Q, robot.GRIPPER_OPEN)
    approach = _unit(LIFT_APPROACH)
    answer = b.reachable(LIFT, yaw=LIFT_YAW, approach=approach)
    assert answer.reachable and answer.assist is not None and "closer" in answer.assist

    settings = b.controller.settings
    nearest: list[float] = []

    def track() -> None:
        q = b.controller.arm_command
        nearest.append(float(np.min(np.minimum(q - robot.JOINT_LOWER, robot.JOINT_UPPER - q))))

    b.controller.tick_callbacks.append(track)
    result = b.move_to_position(LIFT, yaw=LIFT_YAW, approach=approach)
    assert result.success, result.reason
    # The IK went inside the usual margin but kept the close one.
    assert settings.close_margin - 1e-3 <= min(nearest) < settings.joint_margin - 1e-3
    # The next move keeps the usual margin again.
    assert b.controller.ik.limits is b.controller.ik._normal_limits


# The pre-point of a top-down grasp 0.24 m from the base axis, 15 cm above the table (the
# rubbish of a PutRubbishInBin layout, seed 832024987), and its grasp below, base frame, m:
# from the home posture the line falls 5.6 mm short with joints 2 and 4 at their margins.
NEAR_PRE = np.array([0.238, 0.038, 0.167])
NEAR_GRASP = np.array([0.238, 0.038, 0.020])
NEAR_YAW = 1.222


def test_reachable_says_what_a_downward_move_near_the_base_needs_and_the_move_does_it() -> None:
    b = MujocoBackend(render=False)
    b.load_task("reach_target", seed=0)
    answer = b.reachable(NEAR_PRE, yaw=NEAR_YAW)
    assert answer.reachable, answer.reason
    assert answer.assist is not None and "closer to their ranges" in answer.assist
    result = b.move_to_position(NEAR_PRE, yaw=NEAR_YAW)
    assert result.success, result.reason
    q = b.controller.ik.arm_q
    settings = b.controller.settings
    nearest = np.minimum(q - robot.JOINT_LOWER, robot.JOINT_UPPER - q)
    assert np.min(nearest) < settings.joint_margin - 1e-3  # it needed the closer margin

    # The descent from there keeps the close margin rather than jerking the joints back
    # inside the usual one: the servo commands change smoothly, tick by tick.
    assert b.controller.ik.in_close_band(q)
    grasp = b.reachable(NEAR_GRASP, yaw=NEAR_YAW)
    assert grasp.reachable and grasp.assist is None
    commands: list[np.ndarray] = [b.controller.arm_command]
    b.controller.tick_callbacks.append(lambda: commands.append(b.controller.arm_command))
    result = b.move_to_position(NEAR_GRASP, yaw=NEAR_YAW, speed=0.05)
    assert result.success, result.reason
    assert np.abs(np.diff(np.array(commands), axis=0)).max() < 0.012


def test_a_downward_move_inside_the_workspace_goes_the_way_reachable_says() -> None:
    b = MujocoBackend(render=False)
    b.load_task("reach_target", seed=0)
    goal = np.array([0.27, 0.0, 0.20])  # inside the top-down workspace, near its inner bound
    assert not b.workspace.violations(goal)
    answer = b.reachable(goal, yaw=0.0)
    assert answer.reachable and answer.assist is not None and "swivel" in answer.assist
    along, _ = _track_line(b, goal)
    result = b.move_to_position(goal, yaw=0.0)
    assert result.success, result.reason
    assert sum(abs(a) < 5e-4 for a in along) > 50  # the elbow swivelled first, tool still
