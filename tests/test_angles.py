"""One angle wrap for the whole library: into [-period/2, period/2), radians."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from hammr.angles import wrap_angle


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi / 2, -math.pi / 2)],
)
def test_a_turn_wraps_into_minus_pi_to_pi(angle: float, wrapped: float) -> None:
    assert wrap_angle(angle) == pytest.approx(wrapped)


def test_a_shorter_period_wraps_a_square_yaw() -> None:
    assert wrap_angle(math.pi / 3, math.pi / 2) == pytest.approx(math.pi / 3 - math.pi / 2)
    assert wrap_angle(-math.pi / 4, math.pi / 2) == pytest.approx(-math.pi / 4)
    assert wrap_angle(math.pi / 4, math.pi / 2) == pytest.approx(-math.pi / 4)


WRAP = re.compile(r"% \(?(2(\.0)? \* )?(math|np)\.pi( / 2(\.0)?)?\)? - |% period - ")
"""The forms an angle wrap took: ``(a + pi) % (2 * pi) - pi``, ``(a + p / 2) % p - p / 2``..."""

# The motion agent's own helper moves with the agent's restructuring.
ELSEWHERE = {"hammr/agents/grasp.py"}


def test_the_wrap_is_written_once() -> None:
    package = Path(__file__).resolve().parents[1] / "hammr"
    homes = {
        p.relative_to(package.parent).as_posix()
        for p in package.rglob("*.py")
        if WRAP.search(p.read_text())
    }
    assert homes - ELSEWHERE == {"hammr/angles.py"}
