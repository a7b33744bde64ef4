"""Each category's adjustable parameters: defaults and inclusive ranges, metres.

Defaults and ranges start from the HAMMR reference system's parameter table and add the numbers
it left fixed (lift height, drop height, stack clearance).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from hammr.plan import Category, Parameter

__all__ = ["PARAMETER_SPECS", "ParameterSpec", "default_parameters"]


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
_LIFT = (
    "How far the tool rises after the grasp (back along its way in: straight up after a "
    "vertical descent), before moving sideways."
)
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
            "How far the tool pushes beyond first contact with the button's top: far enough "
            "for the button to switch.",
        ),
        ParameterSpec(
            "press_limit",
            0.03,
            0.005,
            0.08,
            "Farthest the press may go beyond first contact. It stops sooner where the button "
            "bottoms out (the robot reports the move blocked), and counts when it went at "
            "least push_depth.",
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
            _LIFT + " Here: the held object must clear the bin's rim.",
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
            _DROP + " Here: above the top of the stack, as measured.",
        ),
        ParameterSpec(
            "stack_clearance",
            0.0,
            0.0,
            0.02,
            "Extra height left above each block already on the stack, beyond the blocks' "
            "measured heights (perception measures each block; this is not the block size): "
            "raise it when the blocks settle higher than they measured.",
        ),
    ),
    Category.PLACE_ON: (
        ParameterSpec("approach_height", 0.15, 0.10, 0.20, _APPROACH),
        ParameterSpec("grasp_offset", 0.015, 0.01, 0.03, _GRASP),
        ParameterSpec("lift_height", 0.10, 0.05, 0.20, _LIFT),
        ParameterSpec(
            "drop_height",
            0.01,
            0.0,
            0.03,
            _DROP + " Here: above the top face of the object it is put on.",
        ),
    ),
}
"""Category -> its parameters, in display order."""


def default_parameters(category: Category) -> dict[str, Parameter]:
    """The category's parameters at their defaults, name -> Parameter."""
    return {spec.name: spec.make() for spec in PARAMETER_SPECS[category]}
