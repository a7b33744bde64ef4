"""Near the base: the elbow's self-motion before a straight line, and reachable() agreeing
with the move that follows."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.sim import MujocoBackend, robot, scene
from hammr.sim.controller import (
    SELF_MOTION_STEP,
    ControllerSettings,
    _ArmIK,
    tool_rotation,
    tool_yaw,
)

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
    ik = _ArmIK(ControllerSettings())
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
    ik = _ArmIK(ControllerSettings())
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
    # From this posture the line alone falls short: reachable() says so, the same each time.
    assert not answers[0].reachable and answers[1] == answers[0]
    assert answers[0].reason is not None and "joint(s) 4" in answers[0].reason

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
    assert backend.reachable(goal, approach=approach).reachable
    along, _ = _track_line(backend, goal)
    result = backend.move_to_position(goal, approach=approach)
    assert result.success, result.reason
    # The tool set off at once (no swivel first): few ticks before it left its start.
    assert sum(abs(a) < 5e-4 for a in along) < 20
