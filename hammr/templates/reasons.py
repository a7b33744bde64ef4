"""Why each step is there: a justification naming its parameters, their values and the reason."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Literal

from hammr.language import TaskSpec
from hammr.plan import Category, Parameter, Primitive, Step, format_length, place_height

__all__ = ["justify_steps"]

P = Primitive


def justify_steps(
    spec: TaskSpec, steps: Sequence[Step], parameters: Mapping[str, Parameter]
) -> tuple[Step, ...]:
    """Renumber ``steps`` from 1 and write each one's justification and gripper state."""
    out: list[Step] = []
    gripper: Literal["open", "closed"] | None = None
    holding = False
    for i, step in enumerate(steps, start=1):
        text = _reason(spec, step, parameters, holding, step.stack_level + 1)
        if step.primitive is P.OPEN_GRIPPER:
            gripper, holding = "open", False
        elif step.primitive is P.CLOSE_GRIPPER:
            holding = bool(out) and out[-1].primitive is P.DESCEND_TO_GRASP
            gripper = "closed"
        out.append(
            Step(
                index=i,
                primitive=step.primitive,
                target=step.target,
                parameters=step.parameters,
                justification=text,
                gripper_after=gripper,
                stack_level=step.stack_level,
            )
        )
    return tuple(out)


def _len(parameters: Mapping[str, Parameter], name: str) -> str:
    return f"{name} = {format_length(parameters[name].value)}"


def _reason(
    spec: TaskSpec,
    step: Step,
    params: Mapping[str, Parameter],
    holding: bool,
    cycle: int,
) -> str:
    cat, obj, dest = spec.category, spec.objects[0], spec.destination
    which = f" (block {cycle} of {spec.count})" if cat is Category.STACK else ""
    prim = step.primitive
    if prim is P.APPROACH_ABOVE:
        if cat is Category.REACH:
            return (
                f"Bring the tool centre {_len(params, 'approach_height')} above the {obj}'s "
                "centre first, so the final move onto it is short and vertical and does not "
                "sweep through the distractor spheres."
            )
        if cat is Category.PUSH:
            return (
                f"Hold the closed fingers {_len(params, 'approach_height')} above the {obj}'s "
                "centre, so the press comes straight down onto the button and not onto its edge."
            )
        return (
            f"Move {_len(params, 'approach_height')} above the {obj}'s centre{which} and turn "
            "the gripper to the block's yaw, so the descent is vertical, the fingers straddle "
            "it square-on and clear its neighbours."
        )
    if prim is P.DESCEND_TO_GRASP:
        return (
            f"Lower the open fingers straight down until the tool is "
            f"{_len(params, 'grasp_offset')} below the {obj}'s top face{which}: deep enough "
            "for the pads to hold it by friction, high enough that the fingertips stay off "
            "the table."
        )
    if prim is P.CLOSE_GRIPPER:
        if cat is Category.PUSH:
            return "Close the fingers so they press the button as one flat, stiff tip."
        return (
            f"Close the gripper on the {obj}{which}; it is held by friction alone, and the "
            "measured finger gap tells whether the grasp succeeded."
        )
    if prim is P.LIFT:
        reason = "clears the table and its neighbours before any sideways move"
        if cat is Category.PICK_AND_PLACE:
            reason = "rises above the bin's rim before moving sideways"
        return (
            f"Lift by {_len(params, 'lift_height')}, back along the way in (straight up "
            f"after a vertical descent), so the {obj} {reason}."
        )
    if prim is P.TRANSPORT_TO:
        if cat is Category.PICK_AND_LIFT:
            return (
                f"Carry the {obj} to the {dest}'s centre, where perception located it: the "
                "task succeeds when the block is held inside that zone."
            )
        if cat is Category.STACK:
            extra = (
                f" plus the measured heights of the {step.stack_level} block(s) already "
                f"stacked and {step.stack_level} x {_len(params, 'stack_clearance')} clearance"
                if step.stack_level
                else ""
            )
            return (
                f"Carry the block to {_len(params, 'approach_height')} above the {dest}{extra}, "
                "so it passes over the stack without touching it."
            )
        if cat is Category.PLACE_ON:
            return (
                f"Carry the {obj} to {_len(params, 'approach_height')} above the {dest}'s top "
                "face, so it passes over the other objects and comes down onto it vertically."
            )
        return (
            f"Carry the {obj} to {_len(params, 'approach_height')} above the {dest}'s rim, so "
            "it passes over the rim without touching it."
        )
    if prim is P.PLACE:
        if cat is Category.STACK:
            level = step.stack_level
            height = place_height(params, step)
            if level:
                extra = f" + {level} x {_len(params, 'stack_clearance')} = {format_length(height)}"
                return (
                    f"Lower the block until its underside is {_len(params, 'drop_height')}{extra}"
                    f" above the top of the {level} block(s) already on the {dest} (their "
                    "heights as perception measured them), so it is let go close to its seat "
                    "and neither bounces nor topples the stack."
                )
            return (
                f"Lower the block until its underside is {_len(params, 'drop_height')} above the "
                f"{dest} (its base), so it is let go close to its seat and neither bounces nor "
                "topples the stack."
            )
        if cat is Category.PLACE_ON:
            return (
                f"Lower the {obj} until its underside is {_len(params, 'drop_height')} above the "
                f"{dest}'s top face (both measured by perception), so it is let go close to its "
                "seat and neither bounces off nor knocks the object below aside."
            )
        return (
            f"Lower the {obj} until it hangs {_len(params, 'drop_height')} above the {dest}'s "
            "rim, so it falls inside and does not bounce off the rim."
        )
    if prim is P.OPEN_GRIPPER:
        if holding:
            where = {
                Category.STACK: "onto the stack",
                Category.PLACE_ON: f"onto the {dest}",
            }.get(cat, f"into the {dest}")
            return f"Open the gripper to release the {obj} {where}."
        return (
            f"Open the gripper fully before approaching, so the fingers can straddle the {obj} "
            "without pushing it."
        )
    if prim is P.PRESS:
        return (
            f"Press straight down on the {obj}'s top, {_len(params, 'push_depth')} beyond first "
            "contact, so the button travels far enough to switch. Where the button goes "
            f"further, keep pressing until it bottoms out, at most "
            f"{_len(params, 'press_limit')} beyond first contact."
        )
    if prim is P.MOVE_TO:
        return (
            f"Move the tool centre onto the {obj}'s centre, where perception located it: the "
            "task succeeds when the tool centre is inside the target."
        )
    if prim is P.RETRACT:
        what = {
            Category.PUSH: "the fingers leave the button and let it spring back",
            Category.STACK: "the fingers leave the stack without dragging its top block",
        }.get(cat, f"the fingers leave the {obj} without dragging it")
        return (
            f"Rise by {_len(params, 'approach_height')}, back along the way in (straight up "
            f"after a vertical descent or a place), so {what}."
        )
    raise AssertionError(f"no reason for {prim}")  # pragma: no cover
