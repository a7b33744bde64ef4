"""Angles in one place: wrapping an angle into one period (radians).

Used by the simulator (controller, oracles, layouts) and by perception alike, so it lives here
at the top level where both may import it.
"""

from __future__ import annotations

import math

__all__ = ["wrap_angle"]


def wrap_angle(angle: float, period: float = 2.0 * math.pi) -> float:
    """``angle`` wrapped into ``[-period / 2, period / 2)``, radians.

    The default period wraps into ``[-pi, pi)``; ``period=pi / 2`` gives a square's yaw (its
    four faces alike), ``period=pi`` a symmetric gripper's.
    """
    return float((angle + period / 2) % period - period / 2)
