"""One step list per category: the primitives, their targets and the parameters each uses.

The geometry of every primitive is documented in :mod:`hammr.plan`.
"""

from __future__ import annotations

from collections.abc import Mapping

from hammr.language import TaskSpec
from hammr.plan import Category, Parameter, Primitive, Step
from hammr.templates.reasons import justify_steps

__all__ = ["build_steps"]

P = Primitive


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
            _raw(P.PRESS, obj, ("push_depth", "press_limit")),
            _raw(P.RETRACT, None, ("approach_height",)),
        ]
    elif spec.category is Category.PICK_AND_LIFT:
        raw = [_raw(P.OPEN_GRIPPER), *_grasp(obj), _raw(P.TRANSPORT_TO, dest)]
    elif spec.category in (Category.PICK_AND_PLACE, Category.PLACE_ON):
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
            spacing = ("stack_clearance",) if level else ()
            raw += [
                *_grasp(obj, level),
                _raw(P.TRANSPORT_TO, dest, ("approach_height", *spacing), level),
                _raw(P.PLACE, dest, ("drop_height", *spacing), level),
                _raw(P.OPEN_GRIPPER, None, (), level),
                _raw(P.RETRACT, None, ("approach_height",), level),
            ]
    return justify_steps(spec, raw, parameters)
