"""The MotionAgent: execute an approved plan (halting on the first failure) or an approved
recovery.
"""

from __future__ import annotations

import time

import numpy as np

from hammr.agents.motion.actions import _Actions
from hammr.agents.motion.faults import _Fault, _Interrupted, _OffPlan
from hammr.agents.motion.grounding import _Grounding, _scene_problem
from hammr.agents.motion.results import CancelToken, ExecutionResult, HaltCause, StepOutcome, _fmt
from hammr.agents.motion.state import _Run
from hammr.agents.perception import SceneEstimate
from hammr.approval import (
    ApprovedPlan,
    ApprovedRecovery,
    RecoveryPlan,
    derive,
    require_approval,
    require_recovery,
)
from hammr.errors import ApprovalError, HammrError
from hammr.grounded import (
    DEFAULT_TOLERANCE,
)
from hammr.plan import Step


class MotionAgent(_Grounding, _Actions):
    """Carries out approved plans through a :class:`RobotBackend`.

    Args:
        backend: the robot (a version-1 backend is wrapped by
            :func:`hammr.backend_compat.adapt`; InvalidInputError if it is none).
        audit: where every action is recorded, or ``None``.
        speed: tool speed of free moves (m/s); ``None`` uses the backend's default.
        slow_speed: tool speed of descents, presses and placements (m/s).
        relocate: called before each stack cycle after the first, with the plan and the current
            scene estimate, to look again (blocks already stacked are left out, nudged ones are
            found where they now are); ``None`` keeps the first estimate throughout.
        after_action: called after every robot action (each move and gripper action) with its
            :class:`ActionRecord`, e.g. to consult a scorer; ``None`` calls nothing. A
            HammrError it raises fails the step (and halts); other exceptions propagate.
        on_step: called as each step starts (with a copy of the step and ``None``) and as it
            ends (with the copy and its :class:`StepOutcome`), e.g. to show progress; ``None``
            calls nothing. What it returns is ignored.
    """

    def execute(
        self,
        approved: ApprovedPlan,
        scene: SceneEstimate,
        *,
        cancel: CancelToken | None = None,
    ) -> ExecutionResult:
        """Execute ``approved`` with object positions from ``scene``.

        Args:
            approved: the seal from :func:`hammr.approval.request_approval`.
            scene: where the objects are now (robot base frame).
            cancel: checked before every robot action and watched while each one runs: once
                set, ``backend.stop()`` is called at once (a move still running is cut short)
                and the result says ``halted_by="interrupted"``. Ctrl-C does the same.

        Raises:
            ApprovalError: ``approved`` is not a valid ApprovedPlan, or its plan is not what the
                templates build (nothing moves).
        """
        require_approval(approved)
        sealed = approved.snapshot()
        plan = sealed.plan()  # the agent's own copy, parsed from the sealed bytes
        if derive(plan).digest != sealed.digest:
            raise ApprovalError(
                "The sealed plan is not what the templates build from it; nothing moves."
            )
        grounded = sealed.grounded()
        started = time.perf_counter()
        run = _Run(plan=plan, scene=scene, grounded=grounded, cancel=cancel, copy=sealed.plan)
        self._log(
            "execution_started",
            digest=plan.digest,
            grounded_digest=None if grounded is None else grounded.digest,
            steps=len(plan.steps),
        )
        outcomes: list[StepOutcome] = []
        halted_by: HaltCause | None = None
        refused = None if grounded is None else _scene_problem(grounded, scene)
        if refused is not None:
            halted_by = "off_plan"
            first = plan.steps[0]
            outcomes.append(StepOutcome(first.index, first.primitive, first.target, False, refused))
        with self._drive.executing(sealed, run) as lease:  # the only way anything moves
            for step in plan.steps if refused is None else ():
                shown = step.model_copy(deep=True)  # callbacks get copies, never the sealed data
                if self._on_step is not None:
                    self._on_step(shown, None)
                try:
                    sealed.check()
                    if plan.compute_digest() != sealed.digest:
                        raise ApprovalError(
                            "The plan changed during execution; the arm stops here."
                        )
                    with lease.at(step.index):
                        outcome = self._step(run, step)
                    cause: HaltCause = "failed_step"
                except (KeyboardInterrupt, _Interrupted):
                    outcome, cause = (
                        self._failed(step, "Interrupted: the arm was stopped."),
                        "interrupted",
                    )
                except ApprovalError as exc:
                    outcome, cause = self._failed(step, str(exc)), "approval"
                except _OffPlan as exc:
                    outcome, cause = self._failed(step, str(exc)), "off_plan"
                except _Fault as exc:
                    outcome, cause = self._failed(step, str(exc)), "fault"
                except HammrError as exc:
                    outcome, cause = self._failed(step, str(exc)), "failed_step"
                except Exception as exc:  # a backend's own error: halt, never a traceback
                    detail = f"The robot backend failed: {type(exc).__name__}: {exc}"
                    outcome, cause = self._failed(step, detail), "fault"
                run.sim_time += outcome.sim_time
                outcomes.append(outcome)
                self._log("action", digest=plan.digest, **outcome.to_dict())
                if self._on_step is not None:
                    self._on_step(shown, outcome)
                if not outcome.success:
                    halted_by = cause
                    break
        failed = outcomes[-1] if outcomes and not outcomes[-1].success else None
        if failed is not None:
            stop_problem = self._stop()
            if stop_problem and failed is outcomes[-1]:
                self._log("stop_failed", digest=plan.digest, error=stop_problem)
        result = ExecutionResult.of(
            plan.digest,
            outcomes,
            sim_time=run.sim_time,
            wall_time=time.perf_counter() - started,
            halted_by=halted_by,
        )
        self._log(
            "execution_finished" if failed is None else "execution_halted",
            digest=plan.digest,
            success=result.success,
            failed_step=result.failed_step,
            error=result.error,
            cause=halted_by,
            sim_time=round(result.sim_time, 4),
        )
        return result

    def recover(
        self, approved: ApprovedRecovery, *, cancel: CancelToken | None = None
    ) -> ExecutionResult:
        """Carry out an approved recovery: its waypoints, then open the gripper.

        The recovery must still start where the tool is (within 2 cm): a recovery proposed for
        another pose is refused (nothing moves). Faults and interruptions halt as in
        :meth:`execute`.

        Raises:
            ApprovalError: ``approved`` is not an approved recovery, or the arm is no longer
                where the recovery starts.
        """
        recovery = require_recovery(approved)
        here = np.array(self._state().tool_position, dtype=float)
        off = float(np.linalg.norm(here - np.asarray(recovery.start)))
        if not off <= DEFAULT_TOLERANCE:
            raise ApprovalError(
                f"The tool is {off * 100:.1f} cm from where the recovery starts; propose and "
                "approve a new one. Nothing moves."
            )
        started = time.perf_counter()
        self._log("recovery_started", digest=recovery.digest, from_digest=recovery.from_digest)
        run = _Run(plan=None, scene=SceneEstimate({}), cancel=cancel)  # type: ignore[arg-type]
        outcomes: list[StepOutcome] = []
        halted_by: HaltCause | None = None
        with self._drive.recovering(approved, run) as lease:  # its sealed waypoints only
            for action in lease.actions:
                index, primitive = action.step.index, action.step.primitive
                try:
                    with lease.at(index):
                        outcome = self._recovery_action(run, action.step, action.goal, recovery)
                    cause: HaltCause = "failed_step"
                except (KeyboardInterrupt, _Interrupted):
                    outcome = StepOutcome(index, primitive, None, False, "Interrupted: stopped.")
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
                self._log("recovery_action", digest=recovery.digest, **outcome.to_dict())
                if not outcome.success:
                    halted_by = cause
                    self._stop()
                    break
        result = ExecutionResult.of(
            recovery.digest,
            outcomes,
            sim_time=sum(o.sim_time for o in outcomes),
            wall_time=time.perf_counter() - started,
            halted_by=halted_by,
        )
        self._log(
            "recovery_finished" if result.success else "execution_halted",
            digest=recovery.digest,
            success=result.success,
            error=result.error,
            cause=halted_by,
        )
        return result

    def _recovery_action(
        self,
        run: _Run,
        step: Step,
        goal: tuple[float, float, float] | None,
        recovery: RecoveryPlan,
    ) -> StepOutcome:
        """One action of an approved recovery: a move to its waypoint ``goal`` (base frame, m)
        or, without one, opening the gripper."""
        if goal is None:
            grip = self._drive.gripper(run, step)
            return StepOutcome(
                step.index, step.primitive, None, True, "Gripper open.", None, None, grip.sim_time
            )
        point = np.asarray(goal, dtype=float)
        moved = self._drive.move(run, step, point, speed=recovery.speed)
        if moved.stopped:
            raise _Interrupted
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
