"""The turn between two looks at one object, modulo its footprint's symmetry (rad)."""

from __future__ import annotations

import math

import pytest

from hammr.perception.symmetry import SQUARE_SHARE, footprint_period, footprint_turn

CUBE = (0.05, 0.05, 0.05)
OBLONG = (0.065, 0.1, 0.04)


def test_periods() -> None:
    assert footprint_period("cube", (0.05, 0.07)) == pytest.approx(math.pi / 2)
    assert footprint_period("bin", (0.2, 0.2)) == pytest.approx(math.pi / 2)
    assert footprint_period("rubbish", OBLONG) == pytest.approx(math.pi)
    assert footprint_period(None, OBLONG) == pytest.approx(math.pi)
    a = 0.1
    b = a * (1 - SQUARE_SHARE) + 1e-4  # just alike
    assert footprint_period(None, (a, b)) == pytest.approx(math.pi / 2)
    assert footprint_period(None, OBLONG, (a, b)) == pytest.approx(math.pi / 2)  # either look
    for kind in ("sphere", "zone", "tomato"):
        assert footprint_period(kind, CUBE) is None


@pytest.mark.parametrize(
    "turn, expected", [(0.0, 0.0), (10.0, 10.0), (-30.0, 30.0), (45.0, 45.0), (80.0, 10.0)]
)
def test_a_cube_repeats_every_quarter_turn(turn: float, expected: float) -> None:
    for k in range(-2, 3):
        b = 0.3 + math.radians(turn) + k * math.pi / 2
        got = footprint_turn("cube", 0.3, CUBE, b, CUBE)
        assert got is not None and math.degrees(got) == pytest.approx(expected, abs=1e-9)


def test_an_oblong_footprint_repeats_every_half_turn_whichever_side_is_told_first() -> None:
    swapped = (OBLONG[1], OBLONG[0], OBLONG[2])
    same = [
        (0.4, OBLONG),
        (0.4 + math.pi, OBLONG),
        (0.4 - math.pi / 2, swapped),
        (0.4 + math.pi / 2, swapped),
    ]
    for yaw, size in same:
        got = footprint_turn("rubbish", 0.4, OBLONG, yaw, size)
        assert got == pytest.approx(0.0, abs=1e-9)
    quarter = footprint_turn("rubbish", 0.4, OBLONG, 0.4 + math.pi / 2, OBLONG)
    assert quarter == pytest.approx(math.pi / 2)
    assert footprint_turn("rubbish", 0.4, OBLONG, 0.4, swapped) == pytest.approx(math.pi / 2)


def test_no_yaw_no_turn_and_a_nan_yaw_is_held_by_no_tolerance() -> None:
    assert footprint_turn("cube", None, CUBE, 0.3, CUBE) is None
    assert footprint_turn("cube", 0.3, CUBE, None, CUBE) is None
    assert footprint_turn("tomato", 0.3, CUBE, 0.9, CUBE) is None
    nan = footprint_turn("cube", 0.3, CUBE, math.nan, CUBE)
    assert nan is not None and not nan <= math.pi
