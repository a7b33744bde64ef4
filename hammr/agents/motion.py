"""MotionAgent: execute an approved plan's steps on a robot, halting on the first failure.

It accepts only an :class:`~hammr.approval.ApprovedPlan`, re-checks its digest before the first
motion, and turns each symbolic step into tool positions relative to the perceived objects
(robot base frame, metres, z up; the geometry of each primitive is documented in
:mod:`hammr.plan`). Every action and its measured result is written to the audit log.

The agent never sees a scorer: whether the task is solved is not its business. Whoever holds
one (``hammr.pipeline.run``, an evaluation) passes ``after_action``, which is called after every
robot action with its :class:`ActionRecord`, and asks the scorer there.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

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
from hammr.approval import ApprovedPlan, require_approval
from hammr.audit import AuditLog
from hammr.backend import GripperResult, MoveResult, RobotBackend
from hammr.backend_compat import adapt
from hammr.errors import HammrError, InvalidInputError, MotionError
from hammr.perception.ground import Object3D
from hammr.plan import Category, Plan, Primitive, Step

__all__ = ["ActionRecord", "ExecutionResult", "MotionAgent", "StepOutcome"]

_SQUARE = 0.005
"""Footprints whose sides differ by less than this (m) are grasped across either side."""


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
    """

    index: int
    primitive: Primitive
    target: str | None
    success: bool
    detail: str
    commanded: NDArray[np.float64] | None = None
    reached: NDArray[np.float64] | None = None
    sim_time: float = 0.0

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
    """

    digest: str
    outcomes: tuple[StepOutcome, ...]
    success: bool
    failed_step: int | None = None
    error: str | None = None
    sim_time: float = 0.0
    wall_time: float = 0.0


@dataclass
class _Run:
    """Mutable state of one execution."""

    plan: Plan
    scene: SceneEstimate
    target: Object3D | None = None  # the object the last approach / grasp was about
    held: Object3D | None = None  # the object held since the last successful grasp
    sim_time: float = 0.0
    yaw: float | None = None  # tool yaw chosen for the current object
    first_level: int = 0  # stack level of the scene estimate's first block (after a re-look)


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

    def execute(self, approved: ApprovedPlan, scene: SceneEstimate) -> ExecutionResult:
        """Execute ``approved`` with object positions from ``scene``.

        Raises:
            ApprovalError: ``approved`` is not a valid ApprovedPlan (nothing moves).
        """
        plan = require_approval(approved)
        started = time.perf_counter()
        run = _Run(plan=plan, scene=scene)
        self._log("execution_started", digest=plan.digest, steps=len(plan.steps))
        outcomes: list[StepOutcome] = []
        for step in plan.steps:
            try:
                outcome = self._step(run, step)
            except HammrError as exc:
                outcome = StepOutcome(step.index, step.primitive, step.target, False, str(exc))
            run.sim_time += outcome.sim_time
            outcomes.append(outcome)
            self._log("action", digest=plan.digest, **outcome.to_dict())
            if not outcome.success:
                break
        failed = outcomes[-1] if outcomes and not outcomes[-1].success else None
        result = ExecutionResult(
            digest=plan.digest,
            outcomes=tuple(outcomes),
            success=failed is None,
            failed_step=None if failed is None else failed.index,
            error=None if failed is None else failed.detail,
            sim_time=run.sim_time,
            wall_time=time.perf_counter() - started,
        )
        self._log(
            "execution_finished" if failed is None else "execution_halted",
            digest=plan.digest,
            success=result.success,
            failed_step=result.failed_step,
            error=result.error,
            sim_time=round(result.sim_time, 4),
        )
        return result

    # ------------------------------------------------------------------ steps
    def _step(self, run: _Run, step: Step) -> StepOutcome:
        p = step.primitive
        if p is Primitive.OPEN_GRIPPER or p is Primitive.CLOSE_GRIPPER:
            return self._gripper(run, step)
        if self._starts_later_cycle(run, step):
            self._look_again(run, step)
        position, speed = self._goal(run, step)
        if p is Primitive.TRANSPORT_TO:
            return self._transport(run, step, position)
        return self._move(run, step, [position], speed)

    def _gripper(self, run: _Run, step: Step) -> StepOutcome:
        action = "open" if step.primitive is Primitive.OPEN_GRIPPER else "close"
        result = self._backend.control_gripper(action)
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

    def _after_descent(self, run: _Run, step: Step) -> bool:
        previous = [s for s in run.plan.steps if s.index < step.index]
        return bool(previous) and previous[-1].primitive is Primitive.DESCEND_TO_GRASP

    def _goal(self, run: _Run, step: Step) -> tuple[NDArray[np.float64], float | None]:
        """Commanded tool position (base frame, m) and speed for a motion step."""
        plan, p = run.plan, step.primitive
        here = np.asarray(self._backend.get_state().tool_position, dtype=float)
        values = {name: param.value for name, param in plan.parameters.items()}
        if p is Primitive.LIFT:
            return here + np.array([0.0, 0.0, values["lift_height"]]), None
        if p is Primitive.RETRACT:
            return here + np.array([0.0, 0.0, values["approach_height"]]), None
        obj = self._object(run, step)
        if p is Primitive.APPROACH_ABOVE:
            run.target = obj
            run.yaw = self._grasp_yaw(run, step, obj, values.get("grasp_offset"))
            return _xy(obj, obj.position[2] + values["approach_height"]), None
        if p is Primitive.DESCEND_TO_GRASP:
            run.target = obj
            return _xy(obj, obj.top_z - values["grasp_offset"]), self._slow
        if p is Primitive.MOVE_TO:
            return np.array(obj.position, dtype=float), self._slow
        if p is Primitive.PRESS:
            return _xy(obj, obj.top_z + self._tip - values["push_depth"]), self._slow
        level = step.stack_level * values.get("stack_spacing", 0.0)
        if p is Primitive.TRANSPORT_TO:
            if plan.category is Category.PICK_AND_LIFT:
                return np.array(obj.position, dtype=float), None
            return _xy(obj, obj.top_z + values["approach_height"] + level), None
        if p is Primitive.PLACE:
            held = run.held
            if held is None:
                raise InvalidInputError(f"Step {step.index} places an object, but none is held.")
            underside = obj.top_z + values["drop_height"] + level
            height = float(held.size[2])
            return _xy(obj, underside + height - values["grasp_offset"]), self._slow
        raise InvalidInputError(f"Step {step.index}: primitive {p.value} is not executable.")

    def _transport(self, run: _Run, step: Step, goal: NDArray[np.float64]) -> StepOutcome:
        """Rise to the goal's height first, then travel level to it."""
        here = np.asarray(self._backend.get_state().tool_position, dtype=float)
        waypoints = []
        if goal[2] > here[2] + 1e-3:
            waypoints.append(np.array([here[0], here[1], goal[2]]))
        waypoints.append(goal)
        return self._move(run, step, waypoints, None)

    def _move(
        self, run: _Run, step: Step, waypoints: list[NDArray[np.float64]], speed: float | None
    ) -> StepOutcome:
        sim_time = 0.0
        result = None
        for point in waypoints:
            result = self._backend.move_to_position(
                point, yaw=run.yaw, speed=speed if speed is not None else self._speed
            )
            sim_time += result.sim_time
            self._acted(step, result)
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
        try:
            run.scene = self._relocate(run.plan, run.scene)
        except HammrError as exc:
            self._log("relocate_failed", digest=run.plan.digest, step=step.index, error=str(exc))
            return
        run.first_level = step.stack_level
        self._log("relocated", digest=run.plan.digest, step=step.index, objects=run.scene.summary())

    def _grasp_yaw(
        self, run: _Run, step: Step, obj: Object3D, grasp_offset: float | None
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
        state = self._backend.get_state()
        current = float(state.tool_yaw)
        yaw_range = self._capabilities.yaw_range
        grasping = grasp_offset is not None and step.target is not None
        if yaw_range is None:
            if grasping:
                assert grasp_offset is not None
                self._judge_fixed_wrist(run, step, obj, obj.top_z - grasp_offset, current)
            return None
        if grasping:
            assert grasp_offset is not None and step.target is not None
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
