"""The arrival rule: where a move ends at rest, the tool's measured position decides.

A move result is the backend's word; ``get_state()`` is its measurement. A move that ends at
rest (not cut short by ``stop()``) must report the tool where it is measured, and a move that
reports success must have the measured tool within the tolerance of the commanded goal
(``Capabilities.position_tolerance`` is what success means in the protocol; a caller may pass
another tolerance for a call). Its ``error`` is recomputed from the measured position, never
believed. A move that did not succeed (blocked by contact, out of reach) is judged by its
caller from the measured position, as far as it got.

Positions are in the robot base frame, metres.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.faults import _Fault
from hammr.agents.motion.results import _fmt
from hammr.backend import MoveResult

_SLACK = 1e-9
"""Rounding allowed on top of a tolerance, m."""


def tolerance_of(value: object) -> float:
    """``value`` as a tolerance (a positive, finite distance in m); else a fault."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Fault(f"The robot states a position tolerance of {value!r}, not a distance in m.")
    if not (math.isfinite(value) and value > 0.0):
        raise _Fault(f"The robot states a position tolerance of {value!r} m; it must be > 0.")
    return float(value)


def arrived(
    result: MoveResult,
    measured: NDArray[np.float64],
    goal: NDArray[np.float64],
    tolerance: float,
) -> MoveResult:
    """``result`` of a move to ``goal`` that ended at rest, checked against ``measured`` (the
    tool position ``get_state()`` gives after it), with its position the measured one and its
    error the measured distance to ``goal`` (m).

    Raises:
        _Fault: the reported position is more than ``tolerance`` from the measured one, or the
            move reports success while the measured tool is more than ``tolerance`` from
            ``goal``.
    """
    here = np.asarray(measured, dtype=float)
    reported = np.asarray(result.position, dtype=float)
    apart = float(np.linalg.norm(reported - here))
    if not apart <= tolerance + _SLACK:
        raise _Fault(
            f"The robot reported the tool at {_fmt(reported)} after a move, but measures it at "
            f"{_fmt(here)}, {apart * 1000:.1f} mm away (the tolerance is "
            f"{tolerance * 1000:.1f} mm); the arm is stopped. Check the robot's driver and its "
            "position sensing before moving again."
        )
    off = float(np.linalg.norm(here - np.asarray(goal, dtype=float)))
    if result.success and not off <= tolerance + _SLACK:
        raise _Fault(
            f"The robot reported arriving at {_fmt(np.asarray(goal))}, but the tool is measured "
            f"at {_fmt(here)}, {off * 1000:.1f} mm from it (the tolerance is "
            f"{tolerance * 1000:.1f} mm); the arm is stopped. Check the robot's driver and its "
            "position sensing before moving again."
        )
    return replace(result, position=here.copy(), error=off)
