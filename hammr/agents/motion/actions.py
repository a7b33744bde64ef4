"""Carrying out one step on the robot: its moves and gripper actions (each through the drive,
:mod:`hammr.agents.motion.drive`), held to the sealed grounding, with presses judged by how far
they got (the measured tool position).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.faults import _Interrupted, _OffPlan
from hammr.agents.motion.results import StepOutcome, _fmt
from hammr.agents.motion.routes import _Routes
from hammr.agents.motion.state import _name, _Run
from hammr.backend import MoveResult
from hammr.errors import ApprovalError
from hammr.plan import Primitive, Step


class _Actions(_Routes):
    """One step's robot actions."""

    def _step(self, run: _Run, step: Step) -> StepOutcome:
        """Carry out ``step`` of the execution in progress in ``run``.

        Raises:
            ApprovalError: ``run`` has no live execution whose step being executed is ``step``
                (the drive permits nothing else; nothing moves, no callback is called).
        """
        self._drive.permit(run, step)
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
        result = self._drive.gripper(run, step)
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
            if run.held is not None and self._stacks_down(run, step):
                run.stacked.append(run.held)
            run.held = None
        detail = f"Gripper {action}: finger gap {result.opening * 100:.1f} cm" + (
            ", object held." if result.holding else "."
        )
        return StepOutcome(
            step.index, step.primitive, None, True, detail, None, None, result.sim_time
        )

    def _transport(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Rise to the goal's height first, then travel level to it, higher where the held
        object and the hand would come too close to something (:mod:`hammr.agents.clearance`)."""
        self._drive.permit(run, step)
        here = self._here(run)
        waypoints = []
        if goal[2] > here[2] + 1e-3:
            waypoints.append(np.array([here[0], here[1], goal[2]]))
        start = waypoints[-1] if waypoints else here
        waypoints += self._clear_route(run, step, start, goal)
        return self._move(run, step, waypoints, speed)

    def _move(
        self, run: _Run, step: Step, waypoints: list[NDArray[np.float64]], speed: float | None
    ) -> StepOutcome:
        sim_time = 0.0
        result = None
        for point in waypoints:
            try:
                result = self._drive.move(
                    run,
                    step,
                    point,
                    yaw=run.yaw,
                    speed=speed if speed is not None else self._speed,
                    approach=run.approach,
                )
            except _Interrupted as cut:  # the earlier waypoints' robot time is kept too
                raise _Interrupted(sim_time + cut.sim_time) from None
            sim_time += result.sim_time
            self._acted(step, result)
            if result.stopped:
                raise _Interrupted(sim_time)  # the step's robot time so far is kept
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

    def _pressed(self, run: _Run, result: MoveResult) -> float:
        """How far beyond first contact (along the approach, m) a press got."""
        if run.anchor is None:
            return 0.0
        moved = np.asarray(result.position, dtype=float) - run.anchor
        return float(moved @ self._approach_vector(run))
