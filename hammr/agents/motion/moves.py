"""The tool through a step's waypoints, each move through the drive
(:mod:`hammr.agents.motion.drive`), every result told to ``after_action``.

Positions are in the robot base frame, metres; speeds in m/s.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.arm import Arm
from hammr.agents.motion.faults import _Interrupted
from hammr.agents.motion.results import StepOutcome, _fmt
from hammr.agents.motion.state import _Run
from hammr.backend import MoveResult
from hammr.plan import Step

Blocked = Callable[[_Run, Step, MoveResult, NDArray[np.float64], float], StepOutcome | None]
"""Judges a move that contact stopped short: ``(run, step, result, point, sim_time so far)``
to the step's outcome when that counts as done (a press that used its travel), else ``None``
(the step failed)."""


class Moves:
    """Moves the tool through waypoints for one step.

    Args:
        robot: the robot (its drive, its default speed, the action callback).
    """

    def __init__(self, arm: Arm) -> None:
        self._arm = arm

    def __call__(
        self,
        run: _Run,
        step: Step,
        waypoints: list[NDArray[np.float64]],
        speed: float | None,
        *,
        blocked: Blocked | None = None,
    ) -> StepOutcome:
        """Move through ``waypoints`` at ``speed`` (``None``: the agent's free-move speed) with
        the run's yaw and approach; the step's outcome, failed at the first move that fails
        (unless ``blocked`` judges a move that contact stopped done).

        Raises:
            ApprovalError: no live seal permits ``step`` (nothing moves).
            _Interrupted: the cancel token (or Ctrl-C) stopped a move; it carries the step's
                robot time so far.
        """
        arm = self._arm
        sim_time = 0.0
        result = None
        for point in waypoints:
            try:
                result = arm.drive.move(
                    run,
                    step,
                    point,
                    yaw=run.yaw,
                    speed=speed if speed is not None else arm.speed,
                    approach=run.approach,
                )
            except _Interrupted as cut:  # the earlier waypoints' robot time is kept too
                raise _Interrupted(sim_time + cut.sim_time) from None
            sim_time += result.sim_time
            arm.acted(step, result)
            if result.stopped:
                raise _Interrupted(sim_time)  # the step's robot time so far is kept
            if not result.success and result.blocked and blocked is not None:
                done = blocked(run, step, result, point, sim_time)
                if done is not None:
                    return done
            if not result.success:
                detail = f"Move to {_fmt(point)} failed: {result.reason}"
                return StepOutcome(
                    step.index,
                    step.primitive,
                    step.target,
                    False,
                    detail,
                    point,
                    np.asarray(result.position, dtype=float),
                    sim_time,
                )
        assert result is not None
        detail = f"Tool at {_fmt(result.position)} ({result.error * 1000:.1f} mm from the goal)."
        return StepOutcome(
            step.index,
            step.primitive,
            step.target,
            True,
            detail,
            waypoints[-1],
            np.asarray(result.position, dtype=float),
            sim_time,
        )
