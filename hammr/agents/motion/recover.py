"""Carrying out an approved recovery (:meth:`hammr.agents.MotionAgent.recover`): its sealed
waypoints, then opening the gripper, each through the drive's recovery lease.

Positions are in the robot base frame, metres.
"""

from __future__ import annotations

import time

import numpy as np

from hammr.agents.motion.arm import Arm
from hammr.agents.motion.faults import _Fault, _Interrupted
from hammr.agents.motion.results import CancelToken, ExecutionResult, HaltCause, StepOutcome, _fmt
from hammr.agents.motion.state import _Run
from hammr.agents.perception import SceneEstimate
from hammr.approval import ApprovedRecovery, RecoveryPlan, require_recovery, take_recovery
from hammr.errors import ApprovalError
from hammr.grounded import DEFAULT_TOLERANCE
from hammr.plan import Step


def recover(
    arm: Arm, approved: ApprovedRecovery, *, cancel: CancelToken | None = None
) -> ExecutionResult:
    """Carry out ``approved`` on ``arm`` (see :meth:`hammr.agents.MotionAgent.recover`).

    Raises:
        ApprovalError: ``approved`` is not an approved recovery, it already ran (an approval
            runs once), or the arm is no longer where the recovery starts (within 2 cm).
    """
    recovery = require_recovery(approved)
    here = np.array(arm.state().tool_position, dtype=float)
    off = float(np.linalg.norm(here - np.asarray(recovery.start)))
    if not off <= DEFAULT_TOLERANCE:
        raise ApprovalError(
            f"The tool is {off * 100:.1f} cm from where the recovery starts; propose and "
            "approve a new one. Nothing moves."
        )
    try:
        take_recovery(approved)  # an approved recovery runs once, whoever presents it
    except ApprovalError as exc:
        arm.log("recovery_refused", digest=recovery.digest, error=str(exc))
        raise
    started = time.perf_counter()
    arm.log("recovery_started", digest=recovery.digest, from_digest=recovery.from_digest)
    run = _Run(plan=None, scene=SceneEstimate({}), cancel=cancel)  # type: ignore[arg-type]
    outcomes: list[StepOutcome] = []
    halted_by: HaltCause | None = None
    with arm.drive.recovering(approved, run) as lease:  # its sealed waypoints only
        for action in lease.actions:
            index, primitive = action.step.index, action.step.primitive
            try:
                with lease.at(index):
                    outcome = _action(arm, run, action.step, action.goal, recovery)
                cause: HaltCause = "failed_step"
            except (KeyboardInterrupt, _Interrupted) as cut:
                outcome = StepOutcome(
                    index,
                    primitive,
                    None,
                    False,
                    "Interrupted: stopped.",
                    sim_time=getattr(cut, "sim_time", 0.0),  # the robot time it ran
                )
                cause = "interrupted"
            except ApprovalError as exc:
                outcome = StepOutcome(index, primitive, None, False, str(exc))
                cause = "approval"
            except _Fault as exc:
                outcome = StepOutcome(index, primitive, None, False, str(exc))
                cause = "fault"
            except Exception as exc:  # the backend failed: halt, never a traceback
                detail = f"{type(exc).__name__}: {exc}"
                outcome = StepOutcome(index, primitive, None, False, detail)
                cause = "fault"
            outcomes.append(outcome)
            arm.log("recovery_action", digest=recovery.digest, **outcome.to_dict())
            if not outcome.success:
                halted_by = cause
                arm.drive.stop()
                break
    result = ExecutionResult.of(
        recovery.digest,
        outcomes,
        sim_time=sum(o.sim_time for o in outcomes),
        wall_time=time.perf_counter() - started,
        halted_by=halted_by,
    )
    arm.log(
        "recovery_finished" if result.success else "execution_halted",
        digest=recovery.digest,
        success=result.success,
        error=result.error,
        cause=halted_by,
    )
    return result


def _action(
    arm: Arm,
    run: _Run,
    step: Step,
    goal: tuple[float, float, float] | None,
    recovery: RecoveryPlan,
) -> StepOutcome:
    """One action of an approved recovery: a move to its waypoint ``goal`` (base frame, m) or,
    without one, opening the gripper."""
    if goal is None:
        grip = arm.drive.gripper(run, step)
        return StepOutcome(
            step.index, step.primitive, None, True, "Gripper open.", None, None, grip.sim_time
        )
    point = np.asarray(goal, dtype=float)
    moved = arm.drive.move(run, step, point, speed=recovery.speed)
    if moved.stopped:
        raise _Interrupted(moved.sim_time)
    return StepOutcome(
        step.index,
        step.primitive,
        None,
        moved.success,
        f"Tool at {_fmt(moved.position)}" + ("" if moved.success else f": {moved.reason}"),
        point,
        np.array(moved.position, dtype=float),
        moved.sim_time,
    )
