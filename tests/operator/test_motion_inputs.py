"""What a raw move may ask for: a speed from limits.MIN_SPEED to the robot's highest, a yaw in
the wrist's range; a manual session's speed cap no slower than limits.MIN_SPEED. Anything else
is refused as bad input before the robot is asked to move."""

from __future__ import annotations

import math

import pytest
from test_operator import ScriptedRobot, make

from hammr.backend import Capabilities
from hammr.errors import InvalidInputError
from hammr.operator import Bounds, limits
from hammr.operator.manual import ManualSession

BOX = Bounds.parse("-0.1:0.8,-0.8:0.8,0.0:0.7")


@pytest.mark.parametrize("speed", [1e-300, 5e-324, 0.0009, 0.0, -0.1, 1.5, math.nan, math.inf])
def test_a_raw_move_too_slow_or_too_fast_is_refused(tmp_path, speed: float) -> None:
    robot = ScriptedRobot()
    op = make(robot, tmp_path)
    op.open_manual_session(BOX, 0.3, "alice")
    with pytest.raises(InvalidInputError, match="speed"):
        op.move("client", [0.4, 0.0, 0.2], speed=speed)
    assert robot.motions == []
    assert op.move("client", [0.4, 0.0, 0.2], speed=limits.MIN_SPEED).success
    op.close()


@pytest.mark.parametrize("yaw", [1e300, -1e300, math.nan, math.inf, 3.2, -4.0, True, "0"])
def test_a_raw_move_with_a_yaw_outside_the_wrist_is_refused(tmp_path, yaw: object) -> None:
    robot = ScriptedRobot()
    op = make(robot, tmp_path, gated=False)
    with pytest.raises(InvalidInputError, match="yaw"):
        op.move("client", [0.4, 0.0, 0.2], yaw=yaw)  # type: ignore[arg-type]
    assert robot.motions == []
    assert op.move("client", [0.4, 0.0, 0.2], yaw=math.pi).success
    op.close()


def test_the_yaw_range_is_the_robots_own(tmp_path) -> None:
    robot = ScriptedRobot()
    robot.capabilities = Capabilities(yaw_range=(-1.0, 1.0))  # type: ignore[misc]
    op = make(robot, tmp_path, gated=False)
    with pytest.raises(InvalidInputError, match="yaw"):
        op.move("client", [0.4, 0.0, 0.2], yaw=1.5)
    assert op.move("client", [0.4, 0.0, 0.2], yaw=1.0).success
    op.close()


@pytest.mark.parametrize("cap", [1e-300, 0.0005, 0.0, math.nan])
def test_a_manual_session_slower_than_the_slowest_move_is_refused(cap: float) -> None:
    with pytest.raises(InvalidInputError, match="speed_cap"):
        ManualSession.open(BOX, cap, "alice")
    assert ManualSession.open(BOX, limits.MIN_SPEED, "alice").speed_cap == limits.MIN_SPEED
