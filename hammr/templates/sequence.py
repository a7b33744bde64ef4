"""The dependency rule every edited plan must still satisfy.

A grasp before a lift, a lift before carrying, a placement before releasing, the tool behind
an object with the fingers closed before a push and a rise after it, each task's own
preconditions (``PlanningTask.step_problem``), and the task's goal reached at the end
(``PlanningTask.goal_problem``).
"""

from __future__ import annotations

from collections.abc import Sequence

from hammr.errors import EditError
from hammr.language import TaskSpec
from hammr.plan import Primitive, Step
from hammr.tasks import registry
from hammr.tasks.base import SequenceState

__all__ = ["check_sequence"]

P = Primitive


def _describe(step: Step) -> str:
    target = f"({step.target})" if step.target else ""
    return f"step {step.index} {step.primitive.value}{target}"


def _low(state: SequenceState) -> bool:
    return state.pose[0] in {"grasp", "pressed", "placed", "pushed"}


def check_sequence(spec: TaskSpec, steps: Sequence[Step]) -> None:
    """Check that ``steps`` are physically ordered and still achieve the task.

    Raises:
        EditError: naming the first step whose precondition fails, or the goal not reached.
    """
    task = registry.of_kind(spec.category)
    s = SequenceState()
    for step in steps:
        problem = task.step_problem(spec, s, step) or _precondition(spec, s, step)
        if problem:
            raise EditError(f"{_describe(step)} {problem}")
        _advance(spec, s, step)
    goal = task.goal_problem(spec, s)
    if goal:
        raise EditError(goal)


def _precondition(spec: TaskSpec, s: SequenceState, step: Step) -> str | None:
    prim = step.primitive
    moves_sideways = prim in {P.APPROACH_ABOVE, P.APPROACH_BEHIND, P.TRANSPORT_TO, P.MOVE_TO}
    if moves_sideways and _low(s):
        return (
            "would move sideways while the tool is down at an object; it needs the LIFT or "
            "RETRACT before it"
        )
    if prim in {P.APPROACH_ABOVE, P.APPROACH_BEHIND, P.MOVE_TO, P.PRESS, P.PUSH_TO} and s.holding:
        return f"needs empty fingers, but the {s.holding} is still held"
    if prim is P.DESCEND_TO_GRASP:
        if s.pose != ("above", step.target):
            return f"needs the APPROACH_ABOVE({step.target}) right before it"
        if s.gripper != "open":
            return "needs the gripper opened first (OPEN_GRIPPER)"
    if prim is P.LIFT and not s.holding:
        return "needs a grasped object: keep the DESCEND_TO_GRASP and CLOSE_GRIPPER before it"
    if prim is P.TRANSPORT_TO and not s.holding:
        return "needs a grasped object: keep the grasp before it"
    if prim is P.PLACE:
        if not s.holding:
            return "needs a grasped object"
        if s.pose != ("above", step.target):
            return f"needs the TRANSPORT_TO({step.target}) right before it"
    if prim is P.PRESS and s.pose != ("above", step.target):
        return f"needs the APPROACH_ABOVE({step.target}) right before it"
    if prim is P.PUSH_TO:
        if s.pose[0] != "behind":
            return "needs the APPROACH_BEHIND the object to push right before it"
        if s.gripper != "closed":
            return "needs the fingers closed first (CLOSE_GRIPPER), so they push as one"
    if (
        prim is P.OPEN_GRIPPER
        and s.holding
        and (s.pose[0] != "placed" or s.pose[1] != spec.destination)
    ):
        return f"would drop the {s.holding} away from the {spec.destination}; keep the PLACE"
    return None


def _advance(spec: TaskSpec, s: SequenceState, step: Step) -> None:
    prim = step.primitive
    if prim is P.OPEN_GRIPPER:
        if s.holding:
            s.delivered += 1
        s.gripper, s.holding = "open", None
    elif prim is P.CLOSE_GRIPPER:
        if s.pose[0] == "grasp":
            s.holding = s.pose[1]
        s.gripper = "closed"
    elif prim is P.APPROACH_ABOVE or prim is P.TRANSPORT_TO:
        s.pose = ("above", step.target)
    elif prim is P.DESCEND_TO_GRASP:
        s.pose = ("grasp", step.target)
    elif prim is P.PLACE:
        s.pose = ("placed", step.target)
    elif prim is P.PRESS:
        s.pose, s.pressed = ("pressed", step.target), True
    elif prim is P.MOVE_TO:
        s.pose = ("at", step.target)
    elif prim is P.APPROACH_BEHIND:
        s.pose = ("behind", step.target)
    elif prim is P.PUSH_TO:
        s.pose, s.delivered = ("pushed", step.target), s.delivered + 1
    else:  # LIFT, RETRACT
        s.pose = ("free", None)
