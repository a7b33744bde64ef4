"""The gripper primitives, OPEN_GRIPPER and CLOSE_GRIPPER: through the drive, a close after a
grasp descent that holds nothing fails, and an opening after a place onto a stack counts the
block as stacked.
"""

from __future__ import annotations

from hammr.agents.motion.arm import Arm
from hammr.agents.motion.results import StepOutcome
from hammr.agents.motion.state import _name, _Run
from hammr.plan import Primitive, Step


class Gripper:
    """Opens or closes the gripper for a step.

    Args:
        robot: the robot (its drive, the action callback).
    """

    def __init__(self, arm: Arm) -> None:
        self._arm = arm

    def __call__(self, run: _Run, step: Step) -> StepOutcome:
        """Carry out ``step``'s gripper action; its outcome (finger gap in cm).

        Raises:
            ApprovalError: no live seal permits ``step``, or it is no gripper action (nothing
                moves).
        """
        action = "open" if step.primitive is Primitive.OPEN_GRIPPER else "close"
        result = self._arm.drive.gripper(run, step)
        self._arm.acted(step, result)
        grasping = action == "close" and run.target is not None and run.after_descent(step)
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
            if run.held is not None and run.stacks_down(step):
                run.stacked.append(run.held)
            run.held = None
        detail = f"Gripper {action}: finger gap {result.opening * 100:.1f} cm" + (
            ", object held." if result.holding else "."
        )
        return StepOutcome(
            step.index, step.primitive, None, True, detail, None, None, result.sim_time
        )
