"""The MotionAgent: execute an approved plan (halting on the first failure) or an approved
recovery.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from hammr.agents.motion.actions import _Actions
from hammr.agents.motion.faults import _Fault, _Interrupted, _OffPlan
from hammr.agents.motion.grounding import _Grounding
from hammr.agents.motion.look import Eyes, Look, Perceiver, moved_since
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
from hammr.backend import RobotBackend, TaskInfo
from hammr.errors import ApprovalError, HammrError, InvalidInputError, PerceptionError
from hammr.grounded import DEFAULT_TOLERANCE, GroundedPlan
from hammr.perception.detector import Detector
from hammr.plan import Plan, Step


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
        perception: Perceiver | None = None,
        detector: Detector | None = None,
        cameras: Sequence[str] | None = None,
        on_look: Callable[[Look | None], object] | None = None,
        **options: Any,
    ) -> None:
        if on_look is not None and not callable(on_look):
            raise InvalidInputError("on_look must be callable (or None).")
        super().__init__(backend, **options)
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
            ApprovalError: ``approved`` is not a valid ApprovedPlan, or its plan is not what the
                templates build (nothing moves).
            InvalidInputError: ``scene`` is neither a SceneEstimate nor ``None`` (nothing
                moves).
        """
        require_approval(approved)
        if scene is not None and not isinstance(scene, SceneEstimate):
            raise InvalidInputError(
                f"scene must be a SceneEstimate (where the objects were seen) or None (look "
                f"and use what the robot sees), got {type(scene).__name__}; nothing moves."
            )
        sealed = approved.snapshot()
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
        seen, refused, halted_by = self._look_first(plan, scene, grounded, task)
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

    def _look_first(
        self,
        plan: Plan,
        handed: SceneEstimate | None,
        grounded: GroundedPlan | None,
        task: TaskInfo | None,
    ) -> tuple[SceneEstimate | None, str | None, HaltCause | None]:
        """The agent's own look before the first motion (:mod:`hammr.agents.motion.look`):
        ``(scene it saw or None, why nothing moves or None, halt cause or None)``; recorded
        (``looked``) and told to ``on_look``."""
        if self._on_look is not None:
            self._on_look(None)
        t = time.perf_counter()
        sensed = seen = None
        cause: HaltCause | None = None
        try:
            sensed = self._eyes.capture(task)
            seen = self._eyes.perceive(sensed, plan, task)
            refused = moved_since(plan, handed, seen, grounded)
        except KeyboardInterrupt:
            refused, cause = "Interrupted: the arm was stopped.", "interrupted"
        except PerceptionError as exc:
            refused = str(exc) if "nothing moves" in str(exc).lower() else f"{exc} Nothing moves."
            cause = "off_plan"
        except Exception as exc:  # a backend's fault or malformed answer: halt, no traceback
            error = str(exc) if isinstance(exc, HammrError) else f"{type(exc).__name__}: {exc}"
            refused, cause = f"The robot backend failed while the agent looked: {error}", "fault"
        else:
            cause = None if refused is None else "off_plan"
        seconds = _since(t)
        if cause != "interrupted":
            summary = None if seen is None else seen.summary()
            self._log("looked", digest=plan.digest, objects=summary, error=refused, seconds=seconds)
        if self._on_look is not None:
            self._on_look(Look(sensed, seen, refused, seconds))
        return seen, refused, cause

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
                except (KeyboardInterrupt, _Interrupted) as cut:
                    outcome = StepOutcome(
                        index,
                        primitive,
                        None,
                        False,
                        "Interrupted: stopped.",
                        sim_time=getattr(cut, "sim_time", 0.0),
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


def _since(t: float) -> float:
    return round(time.perf_counter() - t, 4)
