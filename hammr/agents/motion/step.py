"""One step's flow, from the sealed step to the robot: the drive permits it, its primitive
reckons the tool goal, the goal is held to the sealed grounding, and the primitive carries it
out through the drive (:mod:`hammr.agents.motion.drive`).

Which primitive does what is the table :meth:`Steps.of` builds; each primitive
(:mod:`.primitives`, :mod:`.gripper`) gets the services it needs passed in. Positions are in
the robot base frame (m), speeds in m/s.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.approaches import Approaches
from hammr.agents.motion.arm import Arm
from hammr.agents.motion.faults import _OffPlan
from hammr.agents.motion.gripper import Gripper
from hammr.agents.motion.moves import Moves
from hammr.agents.motion.primitives import (
    ApproachAbove,
    DescendToGrasp,
    Goal,
    Lift,
    MotionPrimitive,
    MoveTo,
    Place,
    Press,
    Retract,
    TransportTo,
)
from hammr.agents.motion.push import ApproachBehind, PushTo
from hammr.agents.motion.results import StepOutcome, _fmt
from hammr.agents.motion.routes import Routes
from hammr.agents.motion.state import _Run
from hammr.agents.motion.targets import Targets
from hammr.errors import ApprovalError, InvalidInputError
from hammr.plan import Primitive, Step


class Steps:
    """Carries out plan steps, each through its primitive.

    Args:
        robot: the robot (its drive, where the tool is).
        targets: which object a step means, and the re-look between stack cycles.
        gripper: the primitive of OPEN_GRIPPER and CLOSE_GRIPPER.
        motions: the primitive of every step that moves the tool.
        moves: the tool through waypoints (for :meth:`move`).
    """

    def __init__(
        self,
        arm: Arm,
        targets: Targets,
        gripper: Gripper,
        motions: Mapping[Primitive, MotionPrimitive],
        moves: Moves,
    ) -> None:
        self._arm = arm
        self._targets = targets
        self.gripper = gripper
        self.motions = dict(motions)
        self._moves = moves

    @classmethod
    def of(cls, arm: Arm, targets: Targets, approaches: Approaches, routes: Routes) -> Steps:
        """The steps of ``arm``, with a primitive for every :class:`~hammr.plan.Primitive`."""
        moves = Moves(arm)
        motions: dict[Primitive, MotionPrimitive] = {
            Primitive.APPROACH_ABOVE: ApproachAbove(arm, approaches, routes, moves),
            Primitive.DESCEND_TO_GRASP: DescendToGrasp(targets, arm.slow, moves),
            Primitive.LIFT: Lift(moves),
            Primitive.TRANSPORT_TO: TransportTo(arm, targets, routes, moves),
            Primitive.PLACE: Place(targets, arm.slow, moves),
            Primitive.PRESS: Press(targets, arm, moves),
            Primitive.MOVE_TO: MoveTo(targets, arm.slow, moves),
            Primitive.RETRACT: Retract(moves),
            Primitive.APPROACH_BEHIND: ApproachBehind(arm, targets, routes, moves),
            Primitive.PUSH_TO: PushTo(arm, targets, moves),
        }
        return cls(arm, targets, Gripper(arm), motions, moves)

    def __call__(self, run: _Run, step: Step) -> StepOutcome:
        """Carry out ``step`` of the execution in progress in ``run``.

        Raises:
            ApprovalError: ``run`` has no live execution whose step being executed is ``step``
                (the drive permits nothing else; nothing moves, no callback is called).
        """
        self._arm.drive.permit(run, step)
        if step.primitive in (Primitive.OPEN_GRIPPER, Primitive.CLOSE_GRIPPER):
            return self.gripper(run, step)
        if self._targets.starts_later_cycle(run, step):
            self._targets.look_again(run, step)
        position, speed = self.goal(run, step)
        if run.grounded is not None:
            speed = held_to(run, step, position)
        return self.motion(step).carry_out(run, step, position, speed)

    def goal(self, run: _Run, step: Step) -> Goal:
        """Commanded tool position (base frame, m) and speed of a motion step (moves nothing).

        Raises:
            InvalidInputError: the step's primitive does not move the tool.
        """
        here = self._arm.here(run)
        values = {name: param.value for name, param in run.plan.parameters.items()}
        return self.motion(step).goal(run, step, here, values)

    def motion(self, step: Step) -> MotionPrimitive:
        """The primitive that carries ``step`` out.

        Raises:
            InvalidInputError: none moves the tool for ``step``'s primitive.
        """
        primitive = self.motions.get(step.primitive)
        if primitive is None:
            raise InvalidInputError(
                f"Step {step.index}: primitive {step.primitive.value} is not executable."
            )
        return primitive

    def move(
        self, run: _Run, step: Step, waypoints: list[NDArray[np.float64]], speed: float | None
    ) -> StepOutcome:
        """Move the tool through ``waypoints`` for ``step`` (a press judged as a press)."""
        primitive = self.motions.get(step.primitive)
        blocked = primitive.blocked if isinstance(primitive, Press) else None
        return self._moves(run, step, waypoints, speed, blocked=blocked)


def held_to(run: _Run, step: Step, goal: NDArray[np.float64]) -> float | None:
    """Hold a motion step to the sealed grounding: its goal within the tolerance of the goal
    shown, its yaw and approach the ones shown (kept in ``run``). Returns the speed shown.

    Raises:
        ApprovalError: the step does not match its sealed grounding.
        _OffPlan: the goal is off the goal shown by more than the tolerance.
    """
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
