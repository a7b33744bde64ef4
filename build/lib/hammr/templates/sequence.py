"""The dependency rule every edited plan must still satisfy.

A grasp before a lift, a lift before carrying, a placement before releasing over a stack, and the
task's goal reached at the end.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from hammr.errors import EditError
from hammr.language import TaskSpec
from hammr.plan import Category, Primitive, Step

__all__ = ["check_sequence"]

P = Primitive


@dataclass
class _State:
    gripper: str = "unknown"
    holding: str | None = None
    pose: tuple[str, str | None] = ("free", None)
    placed: int = 0
    delivered: int = 0
    pressed: bool = False


def _describe(step: Step) -> str:
    target = f"({step.target})" if step.target else ""
    return f"step {step.index} {step.primitive.value}{target}"


def _low(state: _State) -> bool:
    return state.pose[0] in {"grasp", "pressed", "placed"}


def check_sequence(spec: TaskSpec, steps: Sequence[Step]) -> None:
    """Check that ``steps`` are physically ordered and still achieve the task.

    Raises:
        EditError: naming the first step whose precondition fails, or the goal not reached.
    """
    s = _State()
    for step in steps:
        problem = _precondition(spec, s, step)
        if problem:
            raise EditError(f"{_describe(step)} {problem}")
        _advance(spec, s, step)
    goal = _goal_problem(spec, s)
    if goal:
        raise EditError(goal)


def _precondition(spec: TaskSpec, s: _State, step: Step) -> str | None:
    prim = step.primitive
    if (
        spec.category is Category.STACK
        and prim in {P.APPROACH_ABOVE, P.PLACE}
        and step.stack_level != s.delivered
    ):
        return f"expects {step.stack_level} block(s) stacked, but {s.delivered} would be"
    moves_sideways = prim in {P.APPROACH_ABOVE, P.TRANSPORT_TO, P.MOVE_TO}
    if moves_sideways and _low(s):
        return (
            "would move sideways while the tool is down at an object; it needs the LIFT or "
            "RETRACT before it"
        )
    if prim in {P.APPROACH_ABOVE, P.MOVE_TO, P.PRESS} and s.holding:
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
    if (
        prim is P.OPEN_GRIPPER
        and s.holding
        and (s.pose[0] != "placed" or s.pose[1] != spec.destination)
    ):
        return f"would drop the {s.holding} away from the {spec.destination}; keep the PLACE"
    return None


def _advance(spec: TaskSpec, s: _State, step: Step) -> None:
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
    else:  # LIFT, RETRACT
        s.pose = ("free", None)


def _goal_problem(spec: TaskSpec, s: _State) -> str | None:
    obj = spec.objects[0]
    if spec.category is Category.REACH and s.pose != ("at", obj):
        return f"the plan must end with MOVE_TO({obj}) to reach it"
    if spec.category is Category.PUSH and not s.pressed:
        return f"the plan must PRESS the {obj}"
    if spec.category is Category.PICK_AND_LIFT and (
        s.holding != obj or s.pose != ("above", spec.destination)
    ):
        return f"the plan must end holding the {obj} at the {spec.destination}"
    if spec.category is Category.PICK_AND_PLACE and (s.delivered < 1 or s.holding):
        return f"the plan must release the {obj} into the {spec.destination}"
    if spec.category is Category.PLACE_ON and (s.delivered < 1 or s.holding):
        return f"the plan must release the {obj} on the {spec.destination}"
    if spec.category is Category.STACK and (s.delivered != spec.count or s.holding):
        return f"the plan must place {spec.count} blocks on the {spec.destination} and let go"
    return None
