"""The MotionAgent: execute an approved plan (halting on the first failure) or an approved
recovery, each step through its primitive (:mod:`hammr.agents.motion.step`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.approaches import Approaches
from hammr.agents.motion.arm import Arm
from hammr.agents.motion.faults import _Fault, _Interrupted, _OffPlan
from hammr.agents.motion.grounding import Grounding
from hammr.agents.motion.look import Eyes, Look, Perceiver, look_first
from hammr.agents.motion.recover import recover
from hammr.agents.motion.results import (
    ActionRecord,
    CancelToken,
    ExecutionResult,
    HaltCause,
    StepOutcome,
)
from hammr.agents.motion.routes import Routes
from hammr.agents.motion.state import _Run
from hammr.agents.motion.step import Steps
from hammr.agents.motion.targets import Targets
from hammr.agents.motion.yaw import GraspYaw
from hammr.agents.perception import SceneEstimate
from hammr.approval import ApprovedPlan, ApprovedRecovery, derive, require_approval
from hammr.audit import AuditLog
from hammr.backend import RobotBackend, TaskInfo
from hammr.backend_compat import adapt
from hammr.errors import ApprovalError, BackendError, HammrError, InvalidInputError
from hammr.grounded import DEFAULT_TOLERANCE, DetectionImage, GroundedPlan
from hammr.perception.detector import Detector
from hammr.plan import Plan, Primitive, Step


class MotionAgent:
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
        perception: what locates the plan's objects in the agent's own look before it moves
            (:mod:`hammr.agents.motion.look`), e.g. the caller's :class:`PerceptionAgent`;
            ``None``: a PerceptionAgent with ``detector``.
        detector: the 2D detector of that look when no ``perception`` is given (``None``: the
            embedded colour detector); give the one the caller perceived with.
        cameras: the cameras that look captures, as :class:`SensingAgent` takes them.
        on_look: called as that look starts (with ``None``) and as it ends (with its
            :class:`~hammr.agents.motion.look.Look`: the frames, the scene, why nothing moves),
            e.g. to show progress; ``None`` calls nothing. What it returns is ignored.
    """

    def __init__(
        self,
        backend: RobotBackend,
        *,
        audit: AuditLog | None = None,
        speed: float | None = None,
        slow_speed: float = 0.15,
        relocate: Callable[[Plan, SceneEstimate], SceneEstimate] | None = None,
        after_action: Callable[[ActionRecord], object] | None = None,
        on_step: Callable[[Step, StepOutcome | None], object] | None = None,
        perception: Perceiver | None = None,
        detector: Detector | None = None,
        cameras: Sequence[str] | None = None,
        on_look: Callable[[Look | None], object] | None = None,
    ) -> None:
        if on_look is not None and not callable(on_look):
            raise InvalidInputError("on_look must be callable (or None).")
        if not (isinstance(slow_speed, (int, float)) and 0.0 < slow_speed <= 1.0):
            raise InvalidInputError("slow_speed must be a speed in (0, 1] m/s.")
        self._backend = adapt(backend, audit=audit)
        self._on_step = on_step
        arm = Arm(
            self._backend,
            hand=backend.gripper,
            capabilities=backend.capabilities,
            audit=audit,
            speed=speed,
            slow=float(slow_speed),
            after_action=after_action,
        )
        self._arm = arm
        self._drive = arm.drive  # the one way to the robot's motion
        targets = Targets(arm, relocate)
        approaches = Approaches(arm, targets, GraspYaw(arm, targets))
        self._steps = Steps.of(arm, targets, approaches, Routes(arm))
        self._grounding = Grounding(arm, targets, self._steps)
        self._eyes = Eyes.of(
            self._backend, perception=perception, detector=detector, cameras=cameras
        )
        self._on_look = on_look

    def execute(
        self,
        approved: ApprovedPlan,
        scene: SceneEstimate | None,
        *,
        cancel: CancelToken | None = None,
        task: TaskInfo | None = None,
    ) -> ExecutionResult:
        """Execute ``approved`` in the scene the agent sees, which must hold ``scene``.

        Before the first robot action the agent looks for itself (every camera, perceived
        with its ``perception``): each object the plan acts on, in ``scene`` and in the
        sealed grounded plan, must be within the tolerance (the grounded plan's, else
        :data:`~hammr.grounded.DEFAULT_TOLERANCE`) of where the agent sees it now, or nothing
        moves (``halted_by="off_plan"``, as when an object is not found; a backend fault while
        looking: ``"fault"``). The steps then use the positions of that look, and the result's
        ``scene`` is what it saw.

        Args:
            approved: the seal from :func:`hammr.approval.request_approval`.
            scene: where the caller saw the objects (robot base frame); ``None``: the caller
                has not looked, and the agent's own look is the perception (it moves in what
                it sees, held to the sealed grounded plan when there is one).
            cancel: checked before every robot action and watched while each one runs: once
                set, ``backend.stop()`` is called at once (a move still running is cut short)
                and the result says ``halted_by="interrupted"``. Ctrl-C does the same.
            task: the task loaded, whose nominal object descriptions guide the look (as they
                guided the caller's perception); ``None``: none.

        Raises:
            ApprovalError: ``approved`` is not a valid ApprovedPlan, was already used by an
                execution (an approval runs once: approve the plan again), or its plan is not
                what the templates build (nothing moves).
            InvalidInputError: ``scene`` is neither a SceneEstimate nor ``None`` (nothing
                moves).
        """
        require_approval(approved)
        if scene is not None and not isinstance(scene, SceneEstimate):
            raise InvalidInputError(
                f"scene must be a SceneEstimate (where the objects were seen) or None (look "
                f"and use what the robot sees), got {type(scene).__name__}; nothing moves."
            )
        try:
            sealed = approved.snapshot()  # uses the approval up: it runs once, whoever sends it
        except ApprovalError as exc:
            self._log("execution_refused", digest=approved.digest, error=str(exc))
            raise
        plan = sealed.plan()  # the agent's own copy, parsed from the sealed bytes
        if derive(plan).digest != sealed.digest:
            raise ApprovalError(
                "The sealed plan is not what the templates build from it; nothing moves."
            )
        grounded = sealed.grounded()
        started = time.perf_counter()
        self._log(
            "execution_started",
            digest=plan.digest,
            grounded_digest=None if grounded is None else grounded.digest,
            steps=len(plan.steps),
        )
        outcomes: list[StepOutcome] = []
        halted_by: HaltCause | None = None
        seen, refused, halted_by = look_first(
            self._eyes, plan, scene, grounded, task, log=self._log, on_look=self._on_look
        )
        run = _Run(
            plan=plan,
            scene=seen if seen is not None else SceneEstimate({}),  # nothing runs without one
            grounded=grounded,
            cancel=cancel,
            copy=sealed.plan,
        )
        if refused is not None:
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
                except (KeyboardInterrupt, _Interrupted) as cut:
                    outcome, cause = (
                        replace(
                            self._failed(step, "Interrupted: the arm was stopped."),
                            sim_time=getattr(cut, "sim_time", 0.0),  # the robot time it ran
                        ),
                        "interrupted",
                    )
                except ApprovalError as exc:
                    outcome, cause = self._failed(step, str(exc)), "approval"
                except _OffPlan as exc:
                    outcome, cause = self._failed(step, str(exc)), "off_plan"
                except (_Fault, BackendError) as exc:  # the robot answered nonsense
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
            scene=seen,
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

    def ground(
        self,
        plan: Plan,
        scene: SceneEstimate,
        *,
        image: DetectionImage | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
    ) -> GroundedPlan:
        """Bind ``plan`` to ``scene``: the objects, tool goals, yaws and speeds it will use.

        Moves nothing (it reads the tool's measured pose once). The goals of steps relative to
        the tool (LIFT, RETRACT) are reckoned from the goal before them.

        Raises:
            InvalidInputError: the tolerance is not in (0, 0.1] m, or a step's object was not
                located; PerceptionError: a phrase was not located.
        """
        return self._grounding(plan, scene, image=image, tolerance=tolerance)

    def recover(
        self, approved: ApprovedRecovery, *, cancel: CancelToken | None = None
    ) -> ExecutionResult:
        """Carry out an approved recovery: its waypoints, then open the gripper.

        The recovery must still start where the tool is (within 2 cm): a recovery proposed for
        another pose is refused (nothing moves). Faults and interruptions halt as in
        :meth:`execute`.

        Raises:
            ApprovalError: ``approved`` is not an approved recovery, it already ran (an
                approval runs once), or the arm is no longer where the recovery starts.
        """
        return recover(self._arm, approved, cancel=cancel)

    # ------------------------------------------------------------------ one step
    # Each goes through the drive, which refuses (ApprovalError, nothing moves) a run that no
    # live execution holds, or a step other than the one being executed.
    def _step(self, run: _Run, step: Step) -> StepOutcome:
        """Carry out ``step`` of the execution in progress in ``run``, through its primitive."""
        return self._steps(run, step)

    def _move(
        self, run: _Run, step: Step, waypoints: list[NDArray[np.float64]], speed: float | None
    ) -> StepOutcome:
        """Move the tool through ``waypoints`` (base frame, m) for ``step``."""
        return self._steps.move(run, step, waypoints, speed)

    def _gripper(self, run: _Run, step: Step) -> StepOutcome:
        """Open or close the gripper for ``step``."""
        return self._steps.gripper(run, step)

    def _transport(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Carry a held object to ``goal`` (base frame, m) for ``step``."""
        return self._steps.motions[Primitive.TRANSPORT_TO].carry_out(run, step, goal, speed)

    # ------------------------------------------------- helpers that move nothing
    @staticmethod
    def _failed(step: Step, detail: str) -> StepOutcome:
        return StepOutcome(step.index, step.primitive, step.target, False, detail)

    def _stop(self) -> str | None:
        """Ask the backend to hold where it is; what went wrong, or ``None``."""
        return self._drive.stop()

    def _log(self, event: str, **data: Any) -> None:
        self._arm.log(event, **data)
