"""One template per category: its parameters (defaults, ranges), its steps and their reasons.

Defaults and ranges start from the HAMMR reference system's parameter table and add
the numbers it left fixed (lift height, drop height, stack spacing). Every justification names
the parameters its step uses, with their current values, and the physical reason.

:func:`check_sequence` is the dependency rule every edited plan must still satisfy (a grasp
before a lift, a lift before carrying, a placement before releasing over a stack, ...).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

from hammr.errors import EditError
from hammr.language import TaskSpec
from hammr.plan import Category, Parameter, Primitive, RiskLevel, Step, format_length

__all__ = [
    "PARAMETER_SPECS",
    "ParameterSpec",
    "assess_risk",
    "build_steps",
    "check_sequence",
    "default_parameters",
    "justify_steps",
]

P = Primitive


@dataclass(frozen=True)
class ParameterSpec:
    """Default and inclusive range of one parameter, metres."""

    name: str
    default: float
    min: float
    max: float
    description: str

    def make(self) -> Parameter:
        """The parameter at its default value."""
        return Parameter(
            name=self.name,
            value=self.default,
            min=self.min,
            max=self.max,
            default=self.default,
            description=self.description,
        )


_APPROACH = "Height of the tool centre above the object's centre before the vertical descent."
_GRASP = "How far below the object's top face the fingers close."
_LIFT = "How far the tool rises straight up after the grasp, before moving sideways."
_DROP = "Gap between the held object's underside and the destination's top when released."

PARAMETER_SPECS: Mapping[Category, tuple[ParameterSpec, ...]] = {
    Category.REACH: (
        ParameterSpec(
            "approach_height",
            0.10,
            0.05,
            0.15,
            "Height above the target sphere's centre from which the tool moves onto it.",
        ),
    ),
    Category.PUSH: (
        ParameterSpec(
            "approach_height",
            0.10,
            0.05,
            0.15,
            "Height above the button's centre from which the press starts.",
        ),
        ParameterSpec(
            "push_depth",
            0.005,
            0.001,
            0.007,
            "How far the tool pushes beyond first contact with the button's top; the task "
            "counts a press beyond 3 mm of travel, and the button stops at 7 mm.",
        ),
    ),
    Category.PICK_AND_LIFT: (
        ParameterSpec("approach_height", 0.15, 0.10, 0.20, _APPROACH),
        ParameterSpec("grasp_offset", 0.015, 0.01, 0.03, _GRASP),
        ParameterSpec("lift_height", 0.10, 0.05, 0.20, _LIFT),
    ),
    Category.PICK_AND_PLACE: (
        ParameterSpec("approach_height", 0.15, 0.10, 0.20, _APPROACH),
        ParameterSpec("grasp_offset", 0.015, 0.01, 0.03, _GRASP),
        ParameterSpec(
            "lift_height",
            0.25,
            0.20,
            0.35,
            _LIFT + " The bin's rim stands about 19 cm above the table.",
        ),
        ParameterSpec("drop_height", 0.10, 0.05, 0.15, _DROP + " Here: above the bin's rim."),
    ),
    Category.STACK: (
        ParameterSpec("approach_height", 0.15, 0.10, 0.20, _APPROACH),
        ParameterSpec("grasp_offset", 0.01, 0.01, 0.03, _GRASP),
        ParameterSpec("lift_height", 0.10, 0.05, 0.20, _LIFT),
        ParameterSpec(
            "drop_height",
            0.01,
            0.0,
            0.03,
            _DROP + " Here: above the target plane, plus one block per block already placed.",
        ),
        ParameterSpec(
            "stack_spacing",
            0.05,
            0.045,
            0.06,
            "Height each placed block adds to the stack (the blocks are 5 cm cubes).",
        ),
    ),
}
"""Category -> its parameters, in display order."""


def default_parameters(category: Category) -> dict[str, Parameter]:
    """The category's parameters at their defaults, name -> Parameter."""
    return {spec.name: spec.make() for spec in PARAMETER_SPECS[category]}


# ============================================================================ steps
def _raw(
    primitive: Primitive,
    target: str | None = None,
    parameters: tuple[str, ...] = (),
    level: int = 0,
) -> Step:
    return Step(
        index=1,
        primitive=primitive,
        target=target,
        parameters=parameters,
        justification="-",
        stack_level=level,
    )


def _grasp(obj: str, level: int = 0) -> list[Step]:
    return [
        _raw(P.APPROACH_ABOVE, obj, ("approach_height",), level),
        _raw(P.DESCEND_TO_GRASP, obj, ("grasp_offset",), level),
        _raw(P.CLOSE_GRIPPER, None, (), level),
        _raw(P.LIFT, None, ("lift_height",), level),
    ]


def build_steps(spec: TaskSpec, parameters: Mapping[str, Parameter]) -> tuple[Step, ...]:
    """The category's steps for ``spec``, numbered and justified with ``parameters``."""
    obj, dest = spec.objects[0], spec.destination
    raw: list[Step]
    if spec.category is Category.REACH:
        raw = [_raw(P.APPROACH_ABOVE, obj, ("approach_height",)), _raw(P.MOVE_TO, obj)]
    elif spec.category is Category.PUSH:
        raw = [
            _raw(P.CLOSE_GRIPPER),
            _raw(P.APPROACH_ABOVE, obj, ("approach_height",)),
            _raw(P.PRESS, obj, ("push_depth",)),
            _raw(P.RETRACT, None, ("approach_height",)),
        ]
    elif spec.category is Category.PICK_AND_LIFT:
        raw = [_raw(P.OPEN_GRIPPER), *_grasp(obj), _raw(P.TRANSPORT_TO, dest)]
    elif spec.category is Category.PICK_AND_PLACE:
        raw = [
            _raw(P.OPEN_GRIPPER),
            *_grasp(obj),
            _raw(P.TRANSPORT_TO, dest, ("approach_height",)),
            _raw(P.PLACE, dest, ("drop_height",)),
            _raw(P.OPEN_GRIPPER),
            _raw(P.RETRACT, None, ("approach_height",)),
        ]
    else:
        raw = [_raw(P.OPEN_GRIPPER)]
        for level in range(spec.count):
            spacing = ("stack_spacing",) if level else ()
            raw += [
                *_grasp(obj, level),
                _raw(P.TRANSPORT_TO, dest, ("approach_height", *spacing), level),
                _raw(P.PLACE, dest, ("drop_height", *spacing), level),
                _raw(P.OPEN_GRIPPER, None, (), level),
                _raw(P.RETRACT, None, ("approach_height",), level),
            ]
    return justify_steps(spec, raw, parameters)


# =================================================================== justifications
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
            reason = "rises above the bin's rim (about 19 cm) before moving sideways"
        return f"Lift straight up by {_len(params, 'lift_height')} so the {obj} {reason}."
    if prim is P.TRANSPORT_TO:
        if cat is Category.PICK_AND_LIFT:
            return (
                f"Carry the {obj} to the {dest}'s centre (about 25 cm above the table): the "
                "task succeeds when the block is held inside that zone."
            )
        if cat is Category.STACK:
            extra = (
                f" plus {step.stack_level} x {_len(params, 'stack_spacing')} for the blocks "
                "already stacked"
                if step.stack_level
                else ""
            )
            return (
                f"Carry the block to {_len(params, 'approach_height')} above the {dest}{extra}, "
                "so it passes over the stack without touching it."
            )
        return (
            f"Carry the {obj} to {_len(params, 'approach_height')} above the {dest}'s rim, so "
            "it passes over the rim without touching it."
        )
    if prim is P.PLACE:
        if cat is Category.STACK:
            level = step.stack_level
            height = params["drop_height"].value
            extra = ""
            if level:
                height += level * params["stack_spacing"].value
                extra = f" + {level} x {_len(params, 'stack_spacing')} = {format_length(height)}"
            seat = f"just above the {level} block(s) already there" if level else "its base"
            return (
                f"Lower the block until its underside is {_len(params, 'drop_height')}{extra} "
                f"above the {dest} ({seat}), so it is let go close to its seat and neither "
                "bounces nor topples the stack."
            )
        return (
            f"Lower the {obj} until it hangs {_len(params, 'drop_height')} above the {dest}'s "
            "rim, so it falls inside and does not bounce off the rim."
        )
    if prim is P.OPEN_GRIPPER:
        if holding:
            where = "onto the stack" if cat is Category.STACK else f"into the {dest}"
            return f"Open the gripper to release the {obj} {where}."
        return (
            f"Open the gripper fully before approaching, so the fingers can straddle the {obj} "
            "without pushing it."
        )
    if prim is P.PRESS:
        return (
            f"Press straight down on the {obj}'s top, {_len(params, 'push_depth')} beyond first "
            "contact: the task counts a press once the button travels more than 3 mm, and its "
            "travel ends at 7 mm."
        )
    if prim is P.MOVE_TO:
        return (
            f"Move the tool centre onto the {obj}'s centre: the task succeeds within 5 cm "
            "sideways and 4 cm vertically of it."
        )
    if prim is P.RETRACT:
        what = {
            Category.PUSH: "the fingers leave the button and let it spring back",
            Category.STACK: "the fingers leave the stack without dragging its top block",
        }.get(cat, f"the fingers leave the {obj} without dragging it")
        return f"Move straight up by {_len(params, 'approach_height')} so {what}."
    raise AssertionError(f"no reason for {prim}")  # pragma: no cover


# ============================================================================= risk
def assess_risk(spec: TaskSpec) -> tuple[RiskLevel, str]:
    """Risk from the task's structure alone (never from the command's words)."""
    if spec.category is Category.REACH:
        return RiskLevel.LOW, "No object is grasped: the arm only moves its tool to a target."
    if spec.category is Category.PUSH:
        return RiskLevel.LOW, "No object is grasped: the arm only presses a button."
    if spec.category is Category.PICK_AND_LIFT:
        return (
            RiskLevel.MEDIUM,
            "One object is grasped by friction and carried: a misaligned grasp can drop it or "
            "knock a neighbour.",
        )
    if spec.category is Category.PICK_AND_PLACE:
        return (
            RiskLevel.MEDIUM,
            "One object is grasped by friction and carried over the bin's rim: a slip can drop "
            "it outside the bin.",
        )
    return (
        RiskLevel.HIGH,
        f"{spec.count} blocks are grasped and placed in turn, and the stack's state must be "
        "tracked between cycles: one misplaced block can topple every block above it.",
    )


# ======================================================================= dependencies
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
    if spec.category is Category.STACK and (s.delivered != spec.count or s.holding):
        return f"the plan must place {spec.count} blocks on the {spec.destination} and let go"
    return None
