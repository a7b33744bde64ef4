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
from hammr.angles import wrap_angle
from hammr.backend import GripperResult, MoveResult, RobotState
from hammr.backend_checks import MAX_POSITION_TOLERANCE

_SLACK = 1e-9
"""Rounding allowed on top of a tolerance, m."""

YAW_TOLERANCE = math.radians(5.0)
"""How far the measured tool yaw may be from a commanded one after a successful move, rad."""

HAND_SYMMETRY = math.pi
"""The turn about the approach axis that leaves a two-finger gripper as it was, rad."""

GAP_TOLERANCE = 0.005
"""How far a gripper result's finger gap may be from the gap measured after it, m."""


def tolerance_of(value: object) -> float:
    """``value`` as a tolerance: a distance in ``(0, MAX_POSITION_TOLERANCE]`` m; else a fault."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise _Fault(
            f"The robot states a position_tolerance of {value!r}, not a distance in m; nothing "
            "moved. Fix the backend's capabilities."
        )
    if not (math.isfinite(float(value)) and 0.0 < float(value) <= MAX_POSITION_TOLERANCE):
        raise _Fault(
            f"The robot states a position_tolerance of {value!r} m; it must be in "
            f"(0, {MAX_POSITION_TOLERANCE}] m. Nothing moved; fix the backend's capabilities."
        )
    return float(value)


def yaw_arrived(result: MoveResult, measured_yaw: float, yaw: float) -> None:
    """Check the measured ``tool_yaw`` (rad) after a move commanded to ``yaw`` (rad).

    Raises:
        _Fault: the move reports success while the measured yaw is more than
            :data:`YAW_TOLERANCE` from ``yaw`` (modulo :data:`HAND_SYMMETRY`).
    """
    off = abs(wrap_angle(float(measured_yaw) - float(yaw), HAND_SYMMETRY))
    if result.success and not off <= YAW_TOLERANCE + _SLACK:
        raise _Fault(
            f"The robot reported arriving with the tool turned to {math.degrees(yaw):.1f} deg, "
            f"but measures its yaw at {math.degrees(measured_yaw):.1f} deg, "
            f"{math.degrees(off):.1f} deg off (the tolerance is "
            f"{math.degrees(YAW_TOLERANCE):.1f} deg); the arm is stopped. Check the robot's wrist "
            "and its yaw sensing before moving again."
        )


def gripped(
    result: GripperResult, measured: RobotState, action: str, max_opening: float
) -> GripperResult:
    """``result`` of the gripper ``action``, checked against ``measured`` (the state
    ``get_state()`` gives after it) and the hand's ``max_opening`` (m), its gap the measured one.

    Raises:
        _Fault: the result is of another action, says ``holding`` where the measured state does
            not (or the reverse), or gives a gap more than :data:`GAP_TOLERANCE` from the
            measured ``gripper_opening``; or the measured state itself cannot be (a gap outside
            ``[0, max_opening]``, holding with the fingers fully open, or a close that holds
            nothing with the fingers not closed: the gripper did not close).
    """
    if result.action != action:
        raise _Fault(
            f"The robot was asked to {action} the gripper but reports {result.action!r}; the "
            "arm is stopped. Check the robot's gripper driver before moving again."
        )
    gap = float(measured.gripper_opening)
    held = bool(measured.holding)
    apart = abs(float(result.opening) - gap)
    if bool(result.holding) != held or not apart <= GAP_TOLERANCE + _SLACK:
        said = "holding" if result.holding else "not holding"
        seen = "holding" if held else "not holding"
        raise _Fault(
            f"The robot reported the gripper {said} with a finger gap of "
            f"{result.opening * 100:.1f} cm after '{action}', but measures it {seen} with a gap "
            f"of {gap * 100:.1f} cm (the gap tolerance is {GAP_TOLERANCE * 1000:.0f} mm); the arm "
            "is stopped. Check the robot's gripper and its sensing before moving again."
        )
    _plausible(gap, held, action, float(max_opening))
    return replace(result, opening=gap, holding=held)


def _plausible(gap: float, held: bool, action: str, max_opening: float) -> None:
    problem = None
    if not -GAP_TOLERANCE <= gap <= max_opening + GAP_TOLERANCE:
        problem = f"a finger gap of {gap * 100:.1f} cm, outside 0 to {max_opening * 100:.1f} cm"
    elif held and gap >= max_opening - GAP_TOLERANCE:
        problem = f"holding with the fingers open ({gap * 100:.1f} cm)"
    elif action == "close" and not held and gap > GAP_TOLERANCE:
        problem = f"nothing held, yet the fingers stand {gap * 100:.1f} cm apart: it did not close"
    if problem is not None:
        raise _Fault(
            f"After '{action}', the robot measures its gripper {problem}; the arm is stopped. "
            "Check the robot's gripper and its sensing before moving again."
        )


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
