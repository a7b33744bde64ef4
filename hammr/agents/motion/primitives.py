"""The motion primitives: each reckons its tool goal and speed (moves nothing) and carries the
step out through the moves it is given. The geometry of each is documented in :mod:`hammr.plan`;
positions are in the robot base frame (m), speeds in m/s.

Every primitive gets the services it needs passed in (which object a step means, the way in,
routes kept clear of other objects, the moves through the drive); none inherits from another.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.approaches import Approaches, back_along
from hammr.agents.motion.arm import Arm
from hammr.agents.motion.moves import Moves
from hammr.agents.motion.results import StepOutcome, _fmt
from hammr.agents.motion.routes import Routes
from hammr.agents.motion.state import _Run, _xy
from hammr.agents.motion.targets import Targets
from hammr.backend import MoveResult
from hammr.errors import InvalidInputError, MotionError
from hammr.perception.ground import Object3D
from hammr.plan import Primitive, Step

Goal = tuple[NDArray[np.float64], float | None]
"""A motion step's commanded tool position (base frame, m) and speed (m/s; ``None``: the
agent's free-move speed)."""


class MotionPrimitive(Protocol):
    """One primitive that moves the tool."""

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """Where ``step`` sends the tool from ``here`` (base frame, m), with the plan's
        parameter ``values``; moves nothing."""
        ...

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Move the tool for ``step`` to ``goal`` at ``speed``, through the drive."""
        ...


def rise(run: _Run, step: Step, height: float) -> NDArray[np.float64]:
    """How a LIFT or RETRACT moves the tool to rise ``height`` m (base frame, m): back along
    the approach after a grasp descent or a press that came in along it (the reverse of the
    line the arm has just followed), straight up otherwise (after a place or a release, whose
    descent was vertical)."""
    along = run.last_motion(step) in (Primitive.DESCEND_TO_GRASP, Primitive.PRESS)
    return back_along(run.approach_vector() if along else None, height)


def _anchored(run: _Run, obj: Object3D) -> bool:
    """Whether the last approach chose its anchor on ``obj``'s phrase (the step reuses it)."""
    return run.target is not None and run.anchor is not None and run.target.phrase == obj.phrase


class ApproachAbove:
    """APPROACH_ABOVE(obj): to the pre-point of the way in chosen (:mod:`.approaches`), on a
    route kept clear of the other objects; the outcome says which way in and why."""

    def __init__(self, arm: Arm, approaches: Approaches, routes: Routes, moves: Moves):
        self._arm, self._approaches, self._routes, self._moves = arm, approaches, routes, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """The pre-point of the way in chosen (the choice kept in ``run``)."""
        return self._approaches(run, step, values), None

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Along the clear route to ``goal``; the outcome carries the approach chosen.

        Raises:
            ApprovalError: no live seal permits ``step`` (nothing moves, no route is sought).
        """
        self._arm.drive.permit(run, step)
        waypoints = self._routes(run, step, self._arm.here(run), goal)
        outcome = self._moves(run, step, waypoints, speed)
        if run.choice is not None:
            choice = run.choice
            outcome = replace(outcome, approach=choice, detail=f"{outcome.detail} {choice.reason}")
        return outcome


class DescendToGrasp:
    """DESCEND_TO_GRASP(obj): to ``grasp_offset`` below the object's top (the approach's anchor
    where it chose one on this object), slowly; only on an object located with depth."""

    def __init__(self, targets: Targets, slow: float, moves: Moves) -> None:
        self._targets, self._slow, self._moves = targets, slow, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """The grasp point.

        Raises:
            MotionError: the object was located from colour alone (nothing moves).
        """
        obj = self._targets.object(run, step)
        if obj.source != "depth":
            raise MotionError(
                f"Step {step.index}: the {obj.phrase} was located from colour alone "
                f"({obj.source}: its pixels carry no depth of their own), too uncertain to "
                "grasp; nothing moved in this step. Give it a depth the cameras measure."
            )
        if _anchored(run, obj):
            assert run.anchor is not None
            return run.anchor.copy(), self._slow
        run.target = obj
        return _xy(obj, obj.top_z - values["grasp_offset"]), self._slow

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """One move to ``goal``."""
        return self._moves(run, step, [goal], speed)


class Lift:
    """LIFT: up by ``lift_height`` (back along the way in after a grasp descent)."""

    def __init__(self, moves: Moves) -> None:
        self._moves = moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """``lift_height`` above ``here``."""
        return here + rise(run, step, values["lift_height"]), None

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """One move to ``goal``."""
        return self._moves(run, step, [goal], speed)


class Retract:
    """RETRACT: up by ``approach_height`` (back along the way in after a press, from where the
    press was sent)."""

    def __init__(self, moves: Moves) -> None:
        self._moves = moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """``approach_height`` above ``here``, or above a press's goal it followed."""
        if run.pressed_to is not None and run.previous(step) is Primitive.PRESS:
            # a press the button stopped short: rise from where it was sent (as approved)
            here = run.pressed_to
        return here + rise(run, step, values["approach_height"]), None

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """One move to ``goal``."""
        return self._moves(run, step, [goal], speed)


class MoveTo:
    """MOVE_TO(obj): to the object's centre (the approach's anchor on it), slowly."""

    def __init__(self, targets: Targets, slow: float, moves: Moves) -> None:
        self._targets, self._slow, self._moves = targets, slow, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """The object's centre."""
        obj = self._targets.object(run, step)
        if _anchored(run, obj):
            assert run.anchor is not None
            return run.anchor.copy(), self._slow
        return np.array(obj.position, dtype=float), self._slow

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """One move to ``goal``."""
        return self._moves(run, step, [goal], speed)


class Press:
    """PRESS(obj): the fingertips ``push_depth`` (or ``press_limit``) beyond the top along the
    way in, slowly; a move the object stops after ``push_depth`` has used its travel."""

    def __init__(self, targets: Targets, arm: Arm, moves: Moves) -> None:
        self._targets, self._arm, self._moves = targets, arm, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """Where the press is sent (kept in ``run`` for the retract)."""
        obj = self._targets.object(run, step)
        depth = max(values.get("press_limit", 0.0), values["push_depth"])
        if _anchored(run, obj):
            assert run.anchor is not None
            run.pressed_to = run.anchor + depth * run.approach_vector()
        else:
            run.pressed_to = _xy(obj, obj.top_z + self._arm.tip - depth)
        return run.pressed_to.copy(), self._arm.slow

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """One move to ``goal``, judged by how far it got when the object stopped it."""
        return self._moves(run, step, [goal], speed, blocked=self.blocked)

    def blocked(
        self,
        run: _Run,
        step: Step,
        result: MoveResult,
        point: NDArray[np.float64],
        sim_time: float,
    ) -> StepOutcome | None:
        """A press the object stopped: done when it got ``push_depth`` beyond first contact
        (measured along the approach), else ``None``."""
        pressed = _pressed(run, result)
        if not pressed >= run.plan.parameters["push_depth"].value - 1e-4:
            return None
        detail = (
            f"Pressed {pressed * 1000:.1f} mm beyond first contact "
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


def _pressed(run: _Run, result: MoveResult) -> float:
    """How far beyond first contact (along the approach, m) a press got."""
    if run.anchor is None:
        return 0.0
    moved = np.asarray(result.position, dtype=float) - run.anchor
    return float(moved @ run.approach_vector())


class TransportTo:
    """TRANSPORT_TO(dest): rise to the goal's height first, then travel level to
    ``approach_height`` above the destination (its seat in a stack, plus the stack level times
    ``stack_clearance``; a lift target's centre), higher where the held object and the hand
    would come too close to something (:mod:`hammr.agents.clearance`)."""

    def __init__(self, arm: Arm, targets: Targets, routes: Routes, moves: Moves) -> None:
        self._arm, self._targets, self._routes, self._moves = arm, targets, routes, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """Above the destination (or a lift target's centre)."""
        obj = self._targets.object(run, step)
        if run.kind.carries_to_centre:
            return np.array(obj.position, dtype=float), None
        clearance = step.stack_level * values.get("stack_clearance", 0.0)
        seat = self._targets.seat(run, obj)
        return _xy(obj, seat + values["approach_height"] + clearance), None

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Up to the goal's height where it is higher, then along the clear route to it.

        Raises:
            ApprovalError: no live seal permits ``step`` (nothing moves).
        """
        self._arm.drive.permit(run, step)
        here = self._arm.here(run)
        waypoints = []
        if goal[2] > here[2] + 1e-3:
            waypoints.append(np.array([here[0], here[1], goal[2]]))
        start = waypoints[-1] if waypoints else here
        waypoints += self._routes(run, step, start, goal)
        return self._moves(run, step, waypoints, speed)


class Place:
    """PLACE(dest): lower until the held object's underside is the plan's place height above
    the destination's seat (:meth:`hammr.plan.Plan.place_height`), slowly."""

    def __init__(self, targets: Targets, slow: float, moves: Moves) -> None:
        self._targets, self._slow, self._moves = targets, slow, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """The tool where the held object's underside is at the release height.

        Raises:
            InvalidInputError: nothing is held.
        """
        obj = self._targets.object(run, step)
        held = run.held
        if held is None:
            raise InvalidInputError(f"Step {step.index} places an object, but none is held.")
        underside = self._targets.seat(run, obj) + run.plan.place_height(step)
        height = float(held.size[2])
        return _xy(obj, underside + height - values["grasp_offset"]), self._slow

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """One move to ``goal``."""
        return self._moves(run, step, [goal], speed)
