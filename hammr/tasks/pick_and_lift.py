"""pick_and_lift: grasp a coloured block and hold it in the lift target (RLBench's PickAndLift).

Steps: OPEN_GRIPPER, the grasp cycle (APPROACH_ABOVE, DESCEND_TO_GRASP, CLOSE_GRIPPER, LIFT),
TRANSPORT_TO the lift target. Risk MEDIUM: one object is grasped and carried. Units: metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hammr.language.rules import (
    CARRY_VERBS,
    GRASP_VERBS,
    GRASPABLE,
    LIFT_VERBS,
    PlanningError,
    TaskSpec,
    _grasping,
    _has_verb,
    _no_verb,
    _of_kind,
    _several_colours,
    _span,
    _Words,
    object_phrase,
    stacking,
    supported,
)
from hammr.plan import Category, Parameter, RiskLevel, Step
from hammr.plan import Primitive as P
from hammr.tasks.base import PlanningTask, ReferenceFigures, SequenceState, raw_step
from hammr.tasks.registry import register
from hammr.tasks.shared import (
    grasp_cycle,
    grasp_parameters,
    grasp_reason,
    one_object_named,
    open_reason,
)

__all__ = ["PickAndLift"]


class PickAndLift(PlanningTask):
    """Pick up a block chosen by colour and lift it into the (uncoloured) lift target."""

    name = "pick_and_lift"
    category = Category.PICK_AND_LIFT
    summary = (
        "pick up a coloured block and lift it ('pick up the red block and lift it to the target')"
    )
    examples = ("pick up the red block and lift it up to the target",)
    order = 30
    description = "pick up the {object} and lift it into the {destination}"
    perceived = (("{color} cube", "target"), ("lift target", "zone"))
    model_hint = "pick up a coloured block and lift it to the lift target"
    reference = ReferenceFigures(12, 15, "grasp misalignment")
    parameters = grasp_parameters()
    verbs = GRASP_VERBS | LIFT_VERBS | CARRY_VERBS | {"hoist", "elevate"}
    roles = frozenset({"to", "of", "particle", "on"})
    table_anywhere = True
    particles = frozenset({"up", "over", "off", "high", "upward", "upwards", "aloft"})
    object_kinds = GRASPABLE
    destination = "lift target"
    destination_kinds = frozenset({"zone", "target"})
    destination_kind = "zone"

    def claims(self, w: _Words) -> bool:
        graspable = [m for m in w.mentions if m.kind in GRASPABLE]
        return (
            len(graspable) == 1
            and not stacking(w)
            and not any(m.kind == "rubbish" for m in w.mentions)
        )

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        return _read(w)

    def mentioned_kinds(self, spec: TaskSpec) -> tuple[str, ...]:
        return ("zone", "target")

    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        obj = spec.objects[0]
        return [
            raw_step(P.OPEN_GRIPPER),
            *grasp_cycle(obj),
            raw_step(P.TRANSPORT_TO, spec.destination),
        ]

    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        shared = grasp_reason(spec, step, parameters)
        if shared is not None:
            return shared
        if step.primitive is P.OPEN_GRIPPER:
            return open_reason(spec, holding, f"into the {spec.destination}")
        if step.primitive is P.TRANSPORT_TO:
            return (
                f"Carry the {spec.objects[0]} to the {spec.destination}'s centre, where "
                "perception located it: the task succeeds when the block is held inside that "
                "zone."
            )
        raise AssertionError(f"pick_and_lift has no {step.primitive.value} step")

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return (
            RiskLevel.MEDIUM,
            "One object is grasped by friction and carried: a misaligned grasp can drop it or "
            "knock a neighbour.",
        )

    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        obj = spec.objects[0]
        if state.holding != obj or state.pose != ("above", spec.destination):
            return f"the plan must end holding the {obj} at the {spec.destination}"
        return None


def _read(w: _Words) -> tuple[TaskSpec, set[int]]:
    objects = _of_kind(w, set(GRASPABLE))
    obj = objects[0]
    if _has_verb(w, Category.PRESS) or (
        _has_verb(w, Category.REACH) and not _has_verb(w, Category.PICK_AND_LIFT)
    ):
        raise PlanningError(
            f"Blocks can be picked up and lifted, put on another block or stacked, nothing else "
            f"({w.text!r}). {supported()}"
        )
    zones = _of_kind(w, {"zone", "target"})
    plane = _of_kind(w, {"plane", "bin"})
    if plane:
        if plane[0].kind == "bin":
            raise PlanningError(
                f"Only the rubbish goes into the bin, not a block ({w.text!r}). {supported()}"
            )
        raise PlanningError(
            f"One block is not a stack ({w.text!r}): say 'stack 2 {obj.color or 'red'} blocks' "
            f"for a stack on the target plane, or name the block to put it on. {supported()}"
        )
    colours = list(dict.fromkeys([*obj.colors, *(c for z in zones for c in z.colors)]))
    if len(colours) > 1:
        raise _several_colours(w, colours)
    if zones and zones[0].colors:
        raise PlanningError(
            f"The lift target has no colour ({w.text!r}); name the colour of the block: 'pick "
            f"up the red block and lift it to the target'. {supported()}"
        )
    noun, colour = one_object_named(w, obj)
    if not _has_verb(w, Category.PICK_AND_LIFT):
        raise _no_verb(w, noun)
    if not _grasping(w):  # "move the red block into the zone" may slide it along the table
        raise PlanningError(
            f"Say that the {noun} is picked up ({w.text!r}): e.g. 'pick up the {colour} "
            f"{noun} and lift it to the target'. {supported()}"
        )
    used = _span(obj)
    for z in zones:
        used |= _span(z)
    phrase = object_phrase(obj.kind or "cube", obj.noun or "cube", colour)
    spec = TaskSpec(
        category=Category.PICK_AND_LIFT, color=colour, objects=(phrase,), destination="lift target"
    )
    return spec, used


register(PickAndLift())
