"""MotionAgent: execute an approved plan's steps on a robot, halting on the first failure.

It accepts only an :class:`~hammr.approval.ApprovedPlan`, re-checks its digest before the first
motion, and turns each symbolic step into tool positions relative to the perceived objects
(robot base frame, metres, z up; the geometry of each primitive is documented in
:mod:`hammr.plan`). Every action and its measured result is written to the audit log.

How the tool comes at each object is chosen by asking the robot (:mod:`hammr.agents.approach`):
straight down where the arm reaches every point of the step sequence that way, else tilted
(leaning towards the base near it, away from it at the far edge), else with the approach point
brought closer; the choice and its reason go into the audit log (``approach_chosen``) and the
step's outcome, and a grasp, press or reach with no way in fails before anything moves. A
tilted approach is kept until the next approach, so a held object stays level. Pointing down,
approaches are vertical; tilted, they run along the approach axis.

Derive, don't trust, and execute from what was sealed: :meth:`MotionAgent.execute` derives the
sealed plan again (:func:`hammr.approval.derive`), runs from the seal's private snapshot
(:meth:`~hammr.approval.ApprovedPlan.snapshot`), re-checked before every step, and hands
callbacks copies only. When a grounded plan was sealed (:meth:`MotionAgent.ground` made it, the
person saw it), the scene must still match it and every commanded tool position must lie within
its tolerance of the goal shown, with the speeds and yaws shown; otherwise nothing more moves.

Any exception or malformed result (``None``, NaN) from the backend, a cancel token set, or
Ctrl-C halts the plan, calls ``backend.stop()`` and ends in a failed :class:`ExecutionResult`
that says why (``halted_by``); the arm stays where it stopped.

The agent never sees a scorer: whether the task is solved is not its business. Whoever holds
one (``hammr.pipeline.run``, an evaluation) passes ``after_action``, which is called after every
robot action with its :class:`ActionRecord`, and asks the scorer there.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from hammr.agents.approach import ApproachChoice, choose_approach, hand_obstructions, tool_frame
from hammr.agents.clearance import CLEARANCE, box_points, clear_route
from hammr.agents.grasp import (
    DEFAULT_MARGIN,
    best_grasp,
    candidate_yaws,
    check_grasp,
    footprint_extent,
    nearest_yaw_in_range,
    wrap_half_pi,
)
from hammr.agents.perception import SceneEstimate
from hammr.approval import (
    ApprovedPlan,
    ApprovedRecovery,
    derive,
    require_approval,
    require_recovery,
)
from hammr.audit import AuditLog
from hammr.backend import Capabilities, GripperResult, MoveResult, RobotBackend, RobotState
from hammr.backend_compat import adapt
from hammr.errors import ApprovalError, HammrError, InvalidInputError, MotionError
from hammr.grounded import (
    DEFAULT_TOLERANCE,
    DetectionImage,
    GroundedObject,
    GroundedPlan,
    GroundedStep,
)
from hammr.perception.ground import Object3D
from hammr.plan import Category, Plan, Primitive, Step

__all__ = ["ActionRecord", "CancelToken", "ExecutionResult", "MotionAgent", "StepOutcome"]

HaltCause = Literal["failed_step", "fault", "interrupted", "off_plan", "approval"]


class CancelToken(Protocol):
    """Anything with ``is_set()`` (a :class:`threading.Event`): set it to stop the arm."""

    def is_set(self) -> bool: ...


class _Interrupted(Exception):
    """The cancel token was set (or Ctrl-C was pressed)."""


_SQUARE = 0.005
"""Footprints whose sides differ by less than this (m) are grasped across either side."""
_REGIONS = frozenset({"zone"})
"""Object kinds that mark a region of space (a lift target), not a body to keep clear of."""
_YAW_SLACK = math.radians(12.0)
"""How far off an elongated object's narrow axis a grasp may turn when the arm needs it, rad."""


@dataclass(frozen=True, eq=False)
class StepOutcome:
    """What one step did.

    Attributes:
        index: the step's index in the plan.
        primitive: the step's primitive.
        target: the step's symbolic target, or ``None``.
        success: whether the step achieved what it should.
        detail: a sentence on what happened (the reason when it failed).
        commanded: ``(3,)`` last commanded tool position (base frame, m), or ``None``.
        reached: ``(3,)`` measured tool position afterwards (base frame, m), or ``None``.
        sim_time: robot seconds the step took.
        approach: how the tool came at the object and why (an approach step), or ``None``.
    """

    index: int
    primitive: Primitive
    target: str | None
    success: bool
    detail: str
    commanded: NDArray[np.float64] | None = None
    reached: NDArray[np.float64] | None = None
    sim_time: float = 0.0
    approach: ApproachChoice | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data for logs."""
        return {
            "index": self.index,
            "primitive": self.primitive.value,
            "target": self.target,
            "success": self.success,
            "detail": self.detail,
            "commanded": None if self.commanded is None else _round(self.commanded),
            "reached": None if self.reached is None else _round(self.reached),
            "sim_time": round(self.sim_time, 4),
            "approach": None if self.approach is None else self.approach.to_dict(),
        }


@dataclass(frozen=True, eq=False)
class ActionRecord:
    """One robot action the agent carried out, as passed to ``after_action``.

    Attributes:
        step: index of the plan step it belongs to.
        primitive: that step's primitive.
        result: the backend's measured result of the action (a move or a gripper action).
    """

    step: int
    primitive: Primitive
    result: MoveResult | GripperResult


@dataclass(frozen=True, eq=False)
class ExecutionResult:
    """Outcome of executing a plan.

    Attributes:
        digest: digest of the plan that was executed.
        outcomes: one entry per step carried out, in order (the failed one last).
        success: every step succeeded (the plan executed; whether the task is solved is a
            scorer's judgement, see ``hammr.pipeline.EpisodeResult``).
        failed_step: index of the step that failed, or ``None``.
        error: why it failed, or ``None``.
        sim_time: robot seconds spent moving; ``wall_time``: wall seconds.
        halted_by: why execution stopped early: ``"failed_step"`` (a step did not achieve what
            it should), ``"fault"`` (the backend raised or returned something malformed),
            ``"interrupted"`` (cancel token or Ctrl-C), ``"off_plan"`` (the scene or a goal left
            the sealed grounded plan's tolerance), ``"approval"`` (the seal no longer held); or
            ``None`` when every step ran.
        interrupted: ``halted_by == "interrupted"``.
    """

    digest: str
    outcomes: tuple[StepOutcome, ...]
    success: bool
    failed_step: int | None = None
    error: str | None = None
    sim_time: float = 0.0
    wall_time: float = 0.0
    halted_by: HaltCause | None = None

    @property
    def interrupted(self) -> bool:
        """Execution was stopped by a cancel token or Ctrl-C."""
        return self.halted_by == "interrupted"


@dataclass
class _Run:
    """Mutable state of one execution."""

    plan: Plan
    scene: SceneEstimate
    target: Object3D | None = None  # the object the last approach / grasp was about
    held: Object3D | None = None  # the object held since the last successful grasp
    sim_time: float = 0.0
    yaw: float | None = None  # tool yaw chosen for the current object
    approach: tuple[float, float, float] | None = None  # tool approach kept (None: down)
    anchor: NDArray[np.float64] | None = None  # grasp point / touch point / reach centre
    choice: ApproachChoice | None = None  # the latest approach choice (reported once)
    picked: list[NDArray[np.float64]] | None = None  # where grasped blocks were picked up
    first_level: int = 0  # stack level of the scene estimate's first block (after a re-look)
    grounded: GroundedPlan | None = None  # the sealed grounding the motion is held to
    pressed_to: NDArray[np.float64] | None = None  # the latest press's commanded goal
    virtual: NDArray[np.float64] | None = None  # while grounding: where the tool would be
    virtual_yaw: float = 0.0  # while grounding: the yaw the tool would have
    cancel: CancelToken | None = None
    copy: Callable[[], Plan] | None = None  # fresh copies of the plan for callbacks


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
    ) -> None:
        if not (isinstance(slow_speed, (int, float)) and 0.0 < slow_speed <= 1.0):
            raise InvalidInputError("slow_speed must be a speed in (0, 1] m/s.")
        self._backend = adapt(backend, audit=audit)
        self._audit = audit
        self._speed = speed
        self._slow = float(slow_speed)
        self._hand = backend.gripper
        self._capabilities = backend.capabilities
        self._tip = float(self._hand.tip_offset)
        self._relocate = relocate
        self._after_action = after_action
        self._on_step = on_step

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
            cancel: checked before every robot action; once set, the arm is stopped and the
                result says ``halted_by="interrupted"``. Ctrl-C does the same.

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
        for step in plan.steps if refused is None else ():
            shown = step.model_copy(deep=True)  # callbacks get copies, never the sealed data
            if self._on_step is not None:
                self._on_step(shown, None)
            try:
                sealed.check()
                if plan.compute_digest() != sealed.digest:
                    raise ApprovalError("The plan changed during execution; the arm stops here.")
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
        result = ExecutionResult(
            digest=plan.digest,
            outcomes=tuple(outcomes),
            success=failed is None,
            failed_step=None if failed is None else failed.index,
            error=None if failed is None else failed.detail,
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
        actions: list[tuple[Primitive, NDArray[np.float64] | None]] = [
            (Primitive.MOVE_TO, np.asarray(w, dtype=float)) for w in recovery.waypoints
        ]
        if recovery.open_gripper:
            actions.append((Primitive.OPEN_GRIPPER, None))
        outcomes: list[StepOutcome] = []
        halted_by: HaltCause | None = None
        for index, (primitive, goal) in enumerate(actions, start=1):
            try:
                self._checkpoint(run)
                if goal is None:
                    grip = _gripper_result(self._backend.control_gripper("open"))
                    outcome = StepOutcome(
                        index, primitive, None, True, "Gripper open.", None, None, grip.sim_time
                    )
                else:
                    moved = _move_result(
                        self._backend.move_to_position(goal.copy(), speed=recovery.speed)
                    )
                    outcome = StepOutcome(
                        index,
                        primitive,
                        None,
                        moved.success and not moved.stopped,
                        f"Tool at {_fmt(moved.position)}"
                        + ("" if moved.success else f": {moved.reason}"),
                        goal,
                        np.array(moved.position, dtype=float),
                        moved.sim_time,
                    )
                    if moved.stopped:
                        raise _Interrupted
                cause: HaltCause = "failed_step"
            except (KeyboardInterrupt, _Interrupted):
                outcome = StepOutcome(index, primitive, None, False, "Interrupted: stopped.")
                cause = "interrupted"
            except Exception as exc:  # the backend failed: halt, never a traceback
                outcome = StepOutcome(index, primitive, None, False, f"{type(exc).__name__}: {exc}")
                cause = "fault"
            outcomes.append(outcome)
            self._log("recovery_action", digest=recovery.digest, **outcome.to_dict())
            if not outcome.success:
                halted_by = cause
                self._stop()
                break
        failed = outcomes[-1] if not outcomes[-1].success else None
        result = ExecutionResult(
            digest=recovery.digest,
            outcomes=tuple(outcomes),
            success=failed is None,
            failed_step=None if failed is None else failed.index,
            error=None if failed is None else failed.detail,
            sim_time=sum(o.sim_time for o in outcomes),
            wall_time=time.perf_counter() - started,
            halted_by=halted_by,
        )
        self._log(
            "recovery_finished" if failed is None else "execution_halted",
            digest=recovery.digest,
            success=result.success,
            error=result.error,
            cause=halted_by,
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
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)):
            raise InvalidInputError("tolerance must be a distance in metres.")
        if not 0.0 < tolerance <= 0.1:
            raise InvalidInputError("tolerance must be in (0, 0.1] m.")
        state = self._state()
        run = _Run(
            plan=plan,
            scene=scene,
            virtual=np.array(state.tool_position, dtype=float),
            virtual_yaw=float(state.tool_yaw),
        )
        start = tuple(float(v) for v in run.virtual)  # type: ignore[union-attr]
        objects: dict[str, GroundedObject] = {}
        steps: list[GroundedStep] = []
        for step in plan.steps:
            p = step.primitive
            if p is Primitive.OPEN_GRIPPER or p is Primitive.CLOSE_GRIPPER:
                closing = p is Primitive.CLOSE_GRIPPER
                if closing and run.target is not None and self._after_descent(run, step):
                    run.held = run.target
                if not closing:
                    run.held = None
                steps.append(
                    GroundedStep(
                        index=step.index,
                        primitive=p,
                        gripper="close" if closing else "open",
                    )
                )
                continue
            goal, speed = self._goal(run, step)
            key = None
            if step.target is not None:
                obj = self._object(run, step)
                index = self._instance_index(run, step)
                if run.target is not None and run.target.phrase == obj.phrase:
                    chosen = _index_of(run.scene.instances(obj.phrase), run.target)
                    if chosen is not None:
                        obj, index = run.target, chosen
                key = f"{obj.phrase}#{index + 1}"
                objects.setdefault(key, _grounded_object(key, obj, index))
            run.virtual = goal
            if run.yaw is not None:
                run.virtual_yaw = run.yaw
            steps.append(
                GroundedStep(
                    index=step.index,
                    primitive=p,
                    object=key,
                    tool_goal=(float(goal[0]), float(goal[1]), float(goal[2])),
                    relative=p in (Primitive.LIFT, Primitive.RETRACT),
                    yaw=run.yaw,
                    speed=self._resolved(speed),
                    approach=run.approach,
                    approach_reason=(
                        run.choice.reason
                        if p is Primitive.APPROACH_ABOVE and run.choice is not None
                        else None
                    ),
                )
            )
        return GroundedPlan(
            plan_digest=plan.digest,
            task=plan.task,
            objects=tuple(objects.values()),
            steps=tuple(steps),
            tolerance=float(tolerance),
            start_tool_position=start,  # type: ignore[arg-type]
            image=image,
        )

    def _resolved(self, speed: float | None) -> float:
        """The tool speed a move will be commanded with, m/s."""
        if speed is not None:
            return float(speed)
        if self._speed is not None:
            return float(self._speed)
        caps = getattr(self._backend, "capabilities", None)
        return float(
            caps.default_speed if isinstance(caps, Capabilities) else Capabilities().default_speed
        )

    @staticmethod
    def _failed(step: Step, detail: str) -> StepOutcome:
        return StepOutcome(step.index, step.primitive, step.target, False, detail)

    def _stop(self) -> str | None:
        """Ask the backend to hold where it is; what went wrong, or ``None``."""
        stop = getattr(self._backend, "stop", None)
        if not callable(stop):
            return "the backend has no stop()"
        try:
            stop()
        except Exception as exc:  # recorded, never raised: the halt is already under way
            return f"{type(exc).__name__}: {exc}"
        return None

    def _checkpoint(self, run: _Run) -> None:
        if run.cancel is not None and run.cancel.is_set():
            raise _Interrupted

    def _state(self) -> RobotState:
        state = self._backend.get_state()
        if not isinstance(state, RobotState):
            raise _Fault(f"get_state returned {type(state).__name__}, not a RobotState.")
        position = np.asarray(state.tool_position, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise _Fault(f"get_state reported the tool at {state.tool_position!r}, not a position.")
        if not math.isfinite(float(state.tool_yaw)):
            raise _Fault(f"get_state reported a tool yaw of {state.tool_yaw!r}.")
        return state

    def _here(self, run: _Run) -> NDArray[np.float64]:
        if run.virtual is not None:
            return np.array(run.virtual, dtype=float)
        return np.array(self._state().tool_position, dtype=float)

    # ------------------------------------------------------------------ steps
    def _step(self, run: _Run, step: Step) -> StepOutcome:
        p = step.primitive
        if p is Primitive.OPEN_GRIPPER or p is Primitive.CLOSE_GRIPPER:
            return self._gripper(run, step)
        if self._starts_later_cycle(run, step):
            self._look_again(run, step)
        position, speed = self._goal(run, step)
        if run.grounded is not None:
            speed = self._held_to(run, step, position)
        if p is Primitive.TRANSPORT_TO:
            return self._transport(run, step, position, speed)
        waypoints = [position]
        if p is Primitive.APPROACH_ABOVE:
            waypoints = self._clear_route(run, step, self._here(run), position)
        outcome = self._move(run, step, waypoints, speed)
        if p is Primitive.APPROACH_ABOVE and run.choice is not None:
            choice = run.choice
            outcome = replace(outcome, approach=choice, detail=f"{outcome.detail} {choice.reason}")
        return outcome

    def _held_to(self, run: _Run, step: Step, goal: NDArray[np.float64]) -> float | None:
        """Hold a motion step to the sealed grounding: its goal within the tolerance of the
        goal shown, its yaw and speed the ones shown. Returns the speed to command."""
        assert run.grounded is not None
        shown = run.grounded.steps[step.index - 1]
        if shown.primitive is not step.primitive or shown.tool_goal is None:
            raise ApprovalError(f"Step {step.index} does not match its sealed grounding.")
        off = float(np.linalg.norm(goal - np.asarray(shown.tool_goal, dtype=float)))
        if not off <= run.grounded.tolerance:
            raise _OffPlan(
                f"Step {step.index} ({step.primitive.value}) would send the tool to {_fmt(goal)}, "
                f"{off * 100:.1f} cm from the approved {_fmt(np.asarray(shown.tool_goal))}; the "
                f"approved tolerance is {run.grounded.tolerance * 100:.1f} cm. The scene changed: "
                "nothing more moves. Look again and approve a new plan."
            )
        run.yaw = shown.yaw
        run.approach = shown.approach
        return shown.speed

    def _gripper(self, run: _Run, step: Step) -> StepOutcome:
        action = "open" if step.primitive is Primitive.OPEN_GRIPPER else "close"
        self._checkpoint(run)
        result = _gripper_result(self._backend.control_gripper(action))
        self._acted(step, result)
        grasping = action == "close" and run.target is not None and self._after_descent(run, step)
        if grasping and not result.holding:
            detail = (
                f"Closed on {_name(run.target)} but nothing is held (finger gap "
                f"{result.opening * 100:.1f} cm): the grasp missed."
            )
            return StepOutcome(
                step.index, step.primitive, None, False, detail, None, None, result.sim_time
            )
        if grasping:
            run.held = run.target
        if action == "open":
            run.held = None
        detail = f"Gripper {action}: finger gap {result.opening * 100:.1f} cm" + (
            ", object held." if result.holding else "."
        )
        return StepOutcome(
            step.index, step.primitive, None, True, detail, None, None, result.sim_time
        )

    @staticmethod
    def _previous(run: _Run, step: Step) -> Primitive | None:
        previous = [s for s in run.plan.steps if s.index < step.index]
        return previous[-1].primitive if previous else None

    def _after_descent(self, run: _Run, step: Step) -> bool:
        previous = [s for s in run.plan.steps if s.index < step.index]
        return bool(previous) and previous[-1].primitive is Primitive.DESCEND_TO_GRASP

    def _goal(self, run: _Run, step: Step) -> tuple[NDArray[np.float64], float | None]:
        """Commanded tool position (base frame, m) and speed for a motion step."""
        plan, p = run.plan, step.primitive
        here = self._here(run)
        values = {name: param.value for name, param in plan.parameters.items()}
        if p is Primitive.LIFT:
            return here + np.array([0.0, 0.0, values["lift_height"]]), None
        if p is Primitive.RETRACT:
            if run.pressed_to is not None and self._previous(run, step) is Primitive.PRESS:
                # a press the button stopped short: rise from where it was sent (as approved)
                here = run.pressed_to
            return here + np.array([0.0, 0.0, values["approach_height"]]), None
        if p is Primitive.APPROACH_ABOVE:
            return self._approach(run, step, values), None
        obj = self._object(run, step)
        same = run.target is not None and run.anchor is not None and run.target.phrase == obj.phrase
        if p is Primitive.DESCEND_TO_GRASP:
            if same:
                assert run.anchor is not None
                return run.anchor.copy(), self._slow
            run.target = obj
            return _xy(obj, obj.top_z - values["grasp_offset"]), self._slow
        if p is Primitive.MOVE_TO:
            if same:
                assert run.anchor is not None
                return run.anchor.copy(), self._slow
            return np.array(obj.position, dtype=float), self._slow
        if p is Primitive.PRESS:
            depth = max(values.get("press_limit", 0.0), values["push_depth"])
            if same:
                assert run.anchor is not None
                run.pressed_to = run.anchor + depth * self._approach_vector(run)
            else:
                run.pressed_to = _xy(obj, obj.top_z + self._tip - depth)
            return run.pressed_to.copy(), self._slow
        level = step.stack_level * values.get("stack_spacing", 0.0)
        if p is Primitive.TRANSPORT_TO:
            if plan.category is Category.PICK_AND_LIFT:
                return np.array(obj.position, dtype=float), None
            return _xy(obj, obj.top_z + values["approach_height"] + level), None
        if p is Primitive.PLACE:
            held = run.held
            if held is None:
                raise InvalidInputError(f"Step {step.index} places an object, but none is held.")
            underside = obj.top_z + plan.place_height(step)
            height = float(held.size[2])
            return _xy(obj, underside + height - values["grasp_offset"]), self._slow
        raise InvalidInputError(f"Step {step.index}: primitive {p.value} is not executable.")

    def _transport(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Rise to the goal's height first, then travel level to it, higher where the held
        object and the hand would come too close to something (:mod:`hammr.agents.clearance`)."""
        here = self._here(run)
        waypoints = []
        if goal[2] > here[2] + 1e-3:
            waypoints.append(np.array([here[0], here[1], goal[2]]))
        start = waypoints[-1] if waypoints else here
        waypoints += self._clear_route(run, step, start, goal)
        return self._move(run, step, waypoints, speed)

    def _clear_route(
        self, run: _Run, step: Step, start: NDArray[np.float64], goal: NDArray[np.float64]
    ) -> list[NDArray[np.float64]]:
        """Waypoints from ``start`` to ``goal`` keeping ``CLEARANCE`` from the other objects.

        Raises:
            MotionError: the detour that clears them is out of the robot's reach (before
                anything moves in this step).
        """
        points, hang, radius = self._obstacles(run, step)
        route, level = clear_route(start, goal, points, hang=hang, radius=radius)
        if level is None:
            return route
        for point in route[:-1]:
            answer = self._backend.reachable(point, yaw=run.yaw, approach=run.approach)
            if not answer.reachable:
                raise MotionError(
                    f"Step {step.index}: no clear path to {_fmt(goal)}: keeping "
                    f"{CLEARANCE * 100:.0f} cm from the objects around needs the tool at "
                    f"{level:.3f} m, out of reach ({answer.reason}). Nothing moved in this step."
                )
        if run.virtual is None:
            self._log(
                "path_cleared",
                digest=run.plan.digest,
                step=step.index,
                height=round(level, 4),
                clearance=CLEARANCE,
                hang=round(hang, 4),
                waypoints=[_round(p) for p in route],
            )
        return route

    def _obstacles(self, run: _Run, step: Step) -> tuple[NDArray[np.float64], float, float]:
        """What a free move must keep clear of: ``(points (N, 3), hang, radius)`` (m).

        Points: the measured surroundings of the step's object and the footprints of every
        other located object, sampled up to its top; the object acted on (the one approached,
        the one held, the destination) is left out. ``hang``: how far the moving body reaches
        below the tool centre point (the fingertips, or the held object's underside);
        ``radius``: its horizontal reach (the hand, or the held object).
        """
        gripper = self._backend.gripper
        hand = float(math.hypot(gripper.hand_half_length, gripper.hand_half_width))
        hang, radius = float(gripper.tip_offset), hand
        held = run.held if step.primitive is Primitive.TRANSPORT_TO else None
        if held is not None and run.anchor is not None:
            underside = float(held.position[2]) - float(held.size[2]) / 2.0
            hang = max(hang, float(run.anchor[2]) - underside)
            radius = max(radius, float(np.hypot(held.size[0], held.size[1])) / 2.0)
        acted = [o for o in (run.target, held) if o is not None]
        parts: list[NDArray[np.float64]] = []
        if step.target is not None:
            for i, obj in enumerate(run.scene.instances(step.target)):
                if step.primitive is Primitive.TRANSPORT_TO or obj is run.target:
                    acted.append(obj)
                    if obj.kind not in _REGIONS:  # a region's own points surround its goal
                        around = run.scene.points_around(step.target, i).astype(np.float64)
                        if obj is run.target and step.primitive is Primitive.APPROACH_ABOVE:
                            around = _outside_footprint(around, obj)  # its own surface
                        parts.append(around)
        for instances in run.scene.objects.values():
            for obj in instances:
                if any(obj is a for a in acted) or obj.kind in _REGIONS:
                    continue
                parts.append(box_points(obj.position, obj.size, obj.yaw, obj.top_z))
        points = np.concatenate(parts) if parts else np.empty((0, 3))
        return points, hang, radius

    def _move(
        self, run: _Run, step: Step, waypoints: list[NDArray[np.float64]], speed: float | None
    ) -> StepOutcome:
        sim_time = 0.0
        result = None
        for point in waypoints:
            self._checkpoint(run)
            result = _move_result(
                self._backend.move_to_position(
                    point.copy(),
                    yaw=run.yaw,
                    speed=speed if speed is not None else self._speed,
                    approach=run.approach,
                )
            )
            sim_time += result.sim_time
            self._acted(step, result)
            if result.stopped:
                raise _Interrupted
            if (
                not result.success
                and result.blocked
                and step.primitive is Primitive.PRESS
                and self._pressed(run, result) >= run.plan.parameters["push_depth"].value - 1e-4
            ):
                detail = (
                    f"Pressed {self._pressed(run, result) * 1000:.1f} mm beyond first contact "
                    f"until the {step.target} stopped the tool at {_fmt(result.position)}: "
                    "its travel is used."
                )
                return StepOutcome(
                    step.index,
                    step.primitive,
                    step.target,
                    True,
                    detail,
                    point,
                    np.asarray(result.position, dtype=float),
                    sim_time,
                )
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

    # ------------------------------------------------------------------ objects
    def _object(self, run: _Run, step: Step) -> Object3D:
        if step.target is None:
            raise InvalidInputError(f"Step {step.index} ({step.primitive.value}) has no target.")
        instances = run.scene.instances(step.target)
        if run.grounded is not None:
            return _nearest_shown(run.grounded, step, instances)
        index = self._instance_index(run, step)
        if index >= len(instances):
            raise InvalidInputError(
                f"Step {step.index} needs block {index + 1}, but only {len(instances)} "
                f"{step.target!r} were located."
            )
        return instances[index]

    @staticmethod
    def _instance_index(run: _Run, step: Step) -> int:
        """Which instance of the step's target it means: the stack cycle's block, else 0."""
        if run.plan.category is Category.STACK and step.target in run.plan.objects:
            return step.stack_level - run.first_level
        return 0

    def _starts_later_cycle(self, run: _Run, step: Step) -> bool:
        return (
            self._relocate is not None
            and run.plan.category is Category.STACK
            and step.primitive is Primitive.APPROACH_ABOVE
            and step.stack_level > run.first_level
        )

    def _look_again(self, run: _Run, step: Step) -> None:
        """Re-locate the remaining blocks; on failure keep the earlier estimate (and log)."""
        assert self._relocate is not None
        copy = run.copy() if run.copy is not None else run.plan
        try:
            run.scene = self._relocate(copy, run.scene)
        except HammrError as exc:
            self._log("relocate_failed", digest=run.plan.digest, step=step.index, error=str(exc))
            return
        run.first_level = step.stack_level
        self._log("relocated", digest=run.plan.digest, step=step.index, objects=run.scene.summary())

    def _pressed(self, run: _Run, result: MoveResult) -> float:
        """How far beyond first contact (along the approach, m) a press got."""
        if run.anchor is None:
            return 0.0
        moved = np.asarray(result.position, dtype=float) - run.anchor
        return float(moved @ self._approach_vector(run))

    # ------------------------------------------------------------------ approaches
    @staticmethod
    def _approach_vector(run: _Run) -> NDArray[np.float64]:
        return np.array(run.approach if run.approach is not None else (0.0, 0.0, -1.0))

    def _approach(self, run: _Run, step: Step, values: dict[str, float]) -> NDArray[np.float64]:
        """Choose how the tool comes at the step's object; the pre-point (base frame, m).

        Raises:
            MotionError: no way in reaches every point the following steps need (before
                anything moves); the message carries the robot's reasons.
        """
        candidates = self._candidates(run, step)
        refusals: list[str] = []
        for index, obj in candidates:
            found = self._approach_for(run, step, values, index, obj)
            if isinstance(found, list):
                refusals.extend(found)
                continue
            choice, anchor = found
            run.target, run.anchor, run.choice = obj, anchor, choice
            run.yaw, run.approach = choice.yaw, choice.approach
            if run.plan.category is Category.STACK:
                run.picked = [*(run.picked or []), np.array(obj.position, dtype=float)]
            if run.virtual is not None:  # grounding: shown in the grounded plan, not logged
                return anchor - choice.offset * choice.vector
            self._log(
                "approach_chosen",
                digest=run.plan.digest,
                step=step.index,
                target=obj.phrase,
                position=_round(obj.position),
                **choice.to_dict(),
            )
            return anchor - choice.offset * choice.vector
        why = "; ".join(dict.fromkeys(refusals)) or "no candidate"
        raise MotionError(
            f"Step {step.index}: no way in to the {step.target!r} that the arm reaches "
            f"(straight down or tilted): {why}. Nothing moved in this step."
        )

    def _candidates(self, run: _Run, step: Step) -> list[tuple[int, Object3D]]:
        """The objects this approach may be about, in order: for a stack, the cycle's block
        first, then the other located blocks not yet picked; otherwise the one target."""
        obj = self._object(run, step)
        index = self._instance_index(run, step)
        if run.plan.category is not Category.STACK or step.target not in run.plan.objects:
            return [(index, obj)]
        assert step.target is not None
        instances = run.scene.instances(step.target)
        # The cycle's block first: in a grounded run, the one nearest the block shown for
        # approval (a re-look may order the blocks differently), else the cycle's index.
        index = next((i for i, o in enumerate(instances) if o is obj), index)
        picked = run.picked or []
        order = [index, *(i for i in range(len(instances)) if i != index)]
        out = []
        for i in order:
            p = np.asarray(instances[i].position, dtype=float)
            if any(float(np.linalg.norm(p[:2] - q[:2])) < 0.02 for q in picked):
                continue
            out.append((i, instances[i]))
        shown = self._shown_object(run, step)
        if shown is not None:  # the block the operator approved first (found again after a look)
            out.sort(key=lambda c: float(np.linalg.norm(np.asarray(c[1].position)[:2] - shown)))
        return out

    @staticmethod
    def _shown_object(run: _Run, step: Step) -> NDArray[np.float64] | None:
        """``(2,)`` position of the object the sealed grounding shows for this step, if any."""
        if run.grounded is None:
            return None
        key = run.grounded.steps[step.index - 1].object
        for obj in run.grounded.objects:
            if obj.key == key:
                return np.asarray(obj.position, dtype=float)[:2]
        return None

    def _approach_for(
        self, run: _Run, step: Step, values: dict[str, float], index: int, obj: Object3D
    ) -> tuple[ApproachChoice, NDArray[np.float64]] | list[str]:
        """The chosen way in to ``obj`` and its anchor point, or the robot's refusals."""
        height = values["approach_height"]
        category = run.plan.category
        obstructed: Callable[[NDArray[np.float64], float | None], int] | None = None
        if "grasp_offset" in values and category is not Category.PUSH:
            anchor = _xy(obj, obj.top_z - values["grasp_offset"])
            back = float(obj.position[2]) + height - float(anchor[2])
            after = self._after_grasp(run, step, values, anchor)
            yaw = self._grasp_yaw(run, step, obj, values["grasp_offset"], index)
            yaws: list[float | None] = [yaw]
            if yaw is not None and obj.yaw is not None:
                sx, sy = float(obj.size[0]), float(obj.size[1])
                if abs(sx - sy) <= _SQUARE:
                    yaws.append(yaw + math.pi / 2)
                else:  # an elongated object still fits a little off its narrow axis
                    yaws += [yaw + _YAW_SLACK, yaw - _YAW_SLACK]

            def points(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
                return [anchor - off * a, anchor, *after]

            around = run.scene.points_around(obj.phrase, index).astype(np.float64)
            gripper = self._backend.gripper

            def hits(a: NDArray[np.float64], yaw: float | None) -> int:
                if yaw is None:
                    return 0
                return hand_obstructions(around, anchor, tool_frame(yaw, a), gripper)

            obstructed = hits

            what = f"the grasp of the {obj.phrase!r}"
            offsets = [back]
        elif category is Category.PUSH:
            touch = _xy(obj, obj.top_z)
            depth = values.get("push_depth", 0.0)
            back = max(float(obj.position[2]) + height - obj.top_z - self._tip, 0.01)

            def points(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
                start = touch - self._tip * a
                return [start - off * a, start + depth * a]

            anchor_of = lambda a: touch - self._tip * a  # noqa: E731
            yaws = [None]
            what = f"the press on the {obj.phrase!r}"
            offsets = [back, back / 2.0]
        else:
            centre = np.array(obj.position, dtype=float)

            def points(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
                return [centre - off * a, centre]

            yaws = [None]
            what = f"the {obj.phrase!r}"
            offsets = [height, height / 2.0, height / 4.0]
        prefer = None
        if run.grounded is not None:
            shown = run.grounded.steps[step.index - 1]
            prefer = (shown.approach, shown.yaw, shown.approach_reason or "As approved.")
        choice, refusals = choose_approach(
            self._backend,
            np.asarray(obj.position, dtype=float),
            points,
            yaws=yaws,
            offsets=offsets,
            what=what,
            obstructed=obstructed,
            prefer=prefer,
        )
        if choice is None:
            return refusals
        if category is Category.PUSH:
            return choice, anchor_of(choice.vector)
        if "grasp_offset" in values:
            return choice, anchor
        return choice, centre

    def _after_grasp(
        self, run: _Run, step: Step, values: dict[str, float], grasp: NDArray[np.float64]
    ) -> list[NDArray[np.float64]]:
        """Points the tool must reach holding the object, with the grasp's approach: the lift,
        and the carry to the destination when it was located (base frame, m)."""
        lift = grasp + np.array([0.0, 0.0, values.get("lift_height", 0.0)])
        out = [lift]
        later = [
            s
            for s in run.plan.steps
            if s.index > step.index
            and s.primitive is Primitive.TRANSPORT_TO
            and s.stack_level == step.stack_level
        ]
        if not later or later[0].target is None:
            return out
        dest_step = later[0]
        assert dest_step.target is not None
        located = run.scene.instances(dest_step.target)
        if not located:
            return out
        dest = located[0]
        level = dest_step.stack_level * values.get("stack_spacing", 0.0)
        if run.plan.category is Category.PICK_AND_LIFT:
            goal = np.array(dest.position, dtype=float)
        else:
            goal = _xy(dest, dest.top_z + values["approach_height"] + level)
        out.append(np.array([lift[0], lift[1], max(goal[2], lift[2])]))
        out.append(goal)
        return out

    def _grasp_yaw(
        self,
        run: _Run,
        step: Step,
        obj: Object3D,
        grasp_offset: float | None,
        index: int | None = None,
    ) -> float | None:
        """Tool yaw (rad) for the grasp that follows this approach, within the wrist's range.

        From the points around the object: the yaw whose fingers land in free space with the
        most room (see :mod:`hammr.agents.grasp`). Where the points allow none, or the approach
        is not for a grasp: across the narrower side of the object's footprint. A yaw the
        wrist cannot take is turned by pi when that fits its range, else the best yaw within
        it is taken. A fixed wrist (``yaw_range`` ``None``) gets no yaw: the grasp is judged at
        the wrist's own yaw.

        Raises:
            MotionError: the fingers cannot fit around the object at any yaw the wrist can
                take (nothing has moved for this step).
        """
        current = run.virtual_yaw if run.virtual is not None else float(self._state().tool_yaw)
        yaw_range = self._capabilities.yaw_range
        grasping = grasp_offset is not None and step.target is not None
        if yaw_range is None:
            if grasping:
                assert grasp_offset is not None
                self._judge_fixed_wrist(run, step, obj, obj.top_z - grasp_offset, current)
            return None
        if grasping:
            assert grasp_offset is not None and step.target is not None
            if index is None:
                index = self._instance_index(run, step)
            best = best_grasp(
                run.scene.points_around(step.target, index).astype(np.float64),
                obj.position,
                obj.top_z - grasp_offset,
                gripper=self._hand,
                preferred=current,
                yaw_range=yaw_range,
            )
            if best is not None:
                if best.obstructions and not self._fits_somewhere(obj, yaw_range):
                    raise MotionError(self._too_wide(obj))
                return best.yaw
        if obj.yaw is None:
            return None
        sx, sy = float(obj.size[0]), float(obj.size[1])
        if abs(sx - sy) > _SQUARE:
            wanted = [obj.yaw if sx < sy else obj.yaw + math.pi / 2]
        else:
            wanted = [obj.yaw, obj.yaw + math.pi / 2]
        fitted = [nearest_yaw_in_range(y, yaw_range) for y in wanted]
        yaw = min(
            fitted,
            key=lambda y: (footprint_extent(obj.size, obj.yaw, y), abs(wrap_half_pi(y - current))),
        )
        if grasping and not self._fits(obj, yaw):
            raise MotionError(self._too_wide(obj))
        return yaw

    def _fits(self, obj: Object3D, yaw: float) -> bool:
        """Whether the object's footprint fits between the open fingers at ``yaw``."""
        extent = footprint_extent(obj.size, obj.yaw, yaw)
        return extent <= self._hand.max_opening - 2 * DEFAULT_MARGIN

    def _fits_somewhere(self, obj: Object3D, yaw_range: tuple[float, float]) -> bool:
        return any(self._fits(obj, yaw) for yaw in candidate_yaws(yaw_range))

    def _too_wide(self, obj: Object3D) -> str:
        return (
            f"The fingers cannot fit around {_name(obj)}: it is about "
            f"{float(min(obj.size[0], obj.size[1])) * 100:.1f} cm across at its narrowest and "
            f"the gripper opens {self._hand.max_opening * 100:.1f} cm at most."
        )

    def _judge_fixed_wrist(
        self, run: _Run, step: Step, obj: Object3D, grasp_z: float, yaw: float
    ) -> None:
        """A wrist without yaw control grasps at its own yaw: refuse (before moving) when the
        fingers cannot fit there."""
        assert step.target is not None
        points = run.scene.points_around(step.target, self._instance_index(run, step))
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts) >= 10:
            check = check_grasp(pts, obj.position, grasp_z, yaw, self._hand)
            if check.obstructions == 0:
                return
            if self._fits(obj, yaw):
                reason = "a finger or the hand would come down on something beside it"
            else:
                reason = "the object is wider than the open fingers along their closing axis"
        elif self._fits(obj, yaw):
            return
        else:
            reason = "the object is wider than the open fingers along their closing axis"
        raise MotionError(
            f"The wrist cannot turn (fixed at yaw {math.degrees(yaw):.0f} deg) and the fingers "
            f"cannot fit around {_name(obj)} there: {reason}."
        )

    def _acted(self, step: Step, result: MoveResult | GripperResult) -> None:
        if self._after_action is not None:
            if isinstance(result, MoveResult):  # a copy: the callback holds nothing of ours
                result = dataclasses.replace(result, position=np.array(result.position))
            self._after_action(ActionRecord(step.index, step.primitive, result))

    def _log(self, event: str, **data: Any) -> None:
        if self._audit is not None:
            self._audit.record(event, **data)


def _name(obj: Object3D | None) -> str:
    return "the object" if obj is None else repr(obj.phrase)


def _xy(obj: Object3D, z: float) -> NDArray[np.float64]:
    return np.array([obj.position[0], obj.position[1], z], dtype=float)


def _round(v: NDArray[np.float64]) -> list[float]:
    return [round(float(x), 4) for x in v]


def _fmt(v: NDArray[np.float64]) -> str:
    return "(" + ", ".join(f"{float(x):.3f}" for x in v) + ") m"


class _OffPlan(MotionError):
    """The scene or a goal left the sealed grounded plan's tolerance."""


class _Fault(MotionError):
    """The backend returned something malformed."""


def _outside_footprint(points: NDArray[np.float64], obj: Object3D) -> NDArray[np.float64]:
    """The ``(N, 3)`` points outside ``obj``'s measured footprint grown by 1 cm (base frame)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    yaw = 0.0 if obj.yaw is None else float(obj.yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    d = pts[:, :2] - np.asarray(obj.position, dtype=float)[:2]
    u, v = d @ np.array([c, s]), d @ np.array([-s, c])
    half = np.asarray(obj.size, dtype=float)[:2] / 2.0 + 0.01
    inside = (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])
    return np.asarray(pts[~inside])


def _index_of(instances: tuple[Object3D, ...], obj: Object3D) -> int | None:
    """Index of ``obj`` (by identity) among ``instances``, or ``None``."""
    for i, other in enumerate(instances):
        if other is obj:
            return i
    return None


def _move_result(result: object) -> MoveResult:
    """``result`` if it is a well-formed MoveResult; else a fault."""
    if not isinstance(result, MoveResult):
        raise _Fault(f"move_to_position returned {type(result).__name__}, not a MoveResult.")
    position = np.asarray(result.position, dtype=float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise _Fault(f"move_to_position reported the tool at {result.position!r}.")
    if not (isinstance(result.error, (int, float)) and math.isfinite(result.error)):
        raise _Fault(f"move_to_position reported an error of {result.error!r} m.")
    if not (isinstance(result.sim_time, (int, float)) and math.isfinite(result.sim_time)):
        raise _Fault(f"move_to_position reported {result.sim_time!r} s.")
    return result


def _gripper_result(result: object) -> GripperResult:
    """``result`` if it is a well-formed GripperResult; else a fault."""
    if not isinstance(result, GripperResult):
        raise _Fault(f"control_gripper returned {type(result).__name__}, not a GripperResult.")
    if not (isinstance(result.opening, (int, float)) and math.isfinite(result.opening)):
        raise _Fault(f"control_gripper reported a finger gap of {result.opening!r} m.")
    if not (isinstance(result.sim_time, (int, float)) and math.isfinite(result.sim_time)):
        raise _Fault(f"control_gripper reported {result.sim_time!r} s.")
    return result


def _grounded_object(key: str, obj: Object3D, index: int) -> GroundedObject:
    return GroundedObject(
        key=key,
        phrase=obj.phrase,
        instance=index,
        position=(float(obj.position[0]), float(obj.position[1]), float(obj.position[2])),
        top_z=float(obj.top_z),
        size=(float(obj.size[0]), float(obj.size[1]), float(obj.size[2])),
        yaw=None if obj.yaw is None else float(obj.yaw),
        confidence=min(max(float(obj.confidence), 0.0), 1.0),
        cameras=tuple(obj.cameras),
    )


def _nearest_shown(grounded: GroundedPlan, step: Step, instances: tuple[Object3D, ...]) -> Object3D:
    """The located instance nearest to the object the approved step acted on (a re-look may
    order the blocks differently); the tolerance check on the goal decides if it is near enough."""
    key = grounded.steps[step.index - 1].object
    if key is None:
        raise ApprovalError(f"Step {step.index} acts on no object in its sealed grounding.")
    shown = np.asarray(grounded.object(key).position, dtype=float)
    return min(instances, key=lambda o: float(np.linalg.norm(np.asarray(o.position) - shown)))


def _scene_problem(grounded: GroundedPlan, scene: SceneEstimate) -> str | None:
    """Why ``scene`` no longer matches the sealed grounding, or ``None`` when it does."""
    for shown in grounded.objects:
        try:
            instances = scene.instances(shown.phrase)
        except HammrError:
            return f"The {shown.phrase!r} shown for approval is no longer located; nothing moves."
        where = np.asarray(shown.position, dtype=float)
        off = min(float(np.linalg.norm(np.asarray(o.position) - where)) for o in instances)
        if not off <= grounded.tolerance:
            return (
                f"The {shown.key} has moved {off * 100:.1f} cm since the plan was approved (the "
                f"approved tolerance is {grounded.tolerance * 100:.1f} cm); nothing moves. Look "
                "again and approve a new plan."
            )
    return None
