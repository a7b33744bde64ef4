"""place_on: put one coloured block on another block of another colour.

Steps: OPEN_GRIPPER, the grasp cycle, TRANSPORT_TO and PLACE on the other block (both located by
perception), OPEN_GRIPPER, RETRACT. Risk MEDIUM: one object is grasped and set down on another.
Units: metres.
"""

from __future__ import annotations

from collections.abc import Mapping

from hammr.language.rules import (
    CARRY_VERBS,
    COLOR_NAMES,
    GRASP_VERBS,
    GRASPABLE,
    LIFT_VERBS,
    PLACING,
    PUT_VERBS,
    STACK_VERBS,
    PlanningError,
    TaskSpec,
    _has_verb,
    _no_verb,
    _of_kind,
    _placing,
    _several_colours,
    _span,
    _verbs_of,
    _Words,
    object_phrase,
    perceived_destination,
    supported,
)
from hammr.plan import Category, Parameter, RiskLevel
from hammr.tasks.registry import register
from hammr.tasks.shared import (
    PutDownTask,
    drop_spec,
    grasp_parameters,
    length,
    noun_of,
    one_object_named,
)

__all__ = ["PlaceOn"]


class PlaceOn(PutDownTask):
    """Put the block of one colour on the block of another."""

    name = "place_on"
    category = Category.PLACE_ON
    summary = "put one block on another ('put the red block on the green block')"
    examples = ("put the red block on the green block",)
    order = 60
    description = "pick up the {object} and put it on the {destination}"
    perceived = (("{color} cube", "object"), ("{destination}", "destination"))
    model_hint = "put one coloured block on a block of another colour"
    destination_hint = '"COLOUR cube" (the block it goes on)'
    parameters = (
        *grasp_parameters(),
        drop_spec(0.01, 0.0, 0.03, " Here: above the top face of the object it is put on."),
    )
    verbs = GRASP_VERBS | LIFT_VERBS | CARRY_VERBS | PUT_VERBS | STACK_VERBS
    roles = frozenset({"of", "on", "particle"})
    particles = frozenset({"up", "down", "over", "go", "off"})
    object_kinds = GRASPABLE
    release_to = "onto"
    rests = "on"

    def claims(self, w: _Words) -> bool:
        return sum(m.kind in GRASPABLE for m in w.mentions) >= 2

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        return _read(w)

    def uses_word(self, w: _Words, i: int) -> bool:
        return w.roles[i] == "to" and w.toks[i] in {"up", "over"}

    def canonical_destination(self, spec: TaskSpec) -> str | None:
        return perceived_destination(spec)

    def carry_reason(self, spec: TaskSpec, parameters: Mapping[str, Parameter]) -> str:
        return (
            f"Carry the {spec.objects[0]} to {length(parameters, 'approach_height')} above the "
            f"{spec.destination}'s top face, so it passes over the other objects and comes down "
            "onto it vertically."
        )

    def place_reason(self, spec: TaskSpec, parameters: Mapping[str, Parameter]) -> str:
        return (
            f"Lower the {spec.objects[0]} until its underside is "
            f"{length(parameters, 'drop_height')} above the {spec.destination}'s top face (both "
            "measured by perception), so it is let go close to its seat and neither bounces off "
            "nor knocks the object below aside."
        )

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return (
            RiskLevel.MEDIUM,
            f"One object is grasped by friction and set down on the {spec.destination}: a "
            "misplaced release can topple it or push the object below aside.",
        )


def _read(w: _Words) -> tuple[TaskSpec, set[int]]:
    objects = _of_kind(w, set(GRASPABLE))
    if len(objects) > 2:
        raise PlanningError(
            f"Put one block on one other block per command ({w.text!r}). {supported()}"
        )
    first, second = objects
    between = [w.roles[i] for i in range(first.end, second.start)]
    over = {w.toks[i] for i in range(first.end, second.start)} & {"over", "above"}
    if "on" not in between and not (over and _placing(w)):
        if set(between) & {"to"}:
            raise PlanningError(
                f"Say 'on' to put one block on another ({w.text!r}): e.g. 'put the "
                f"{first.color or 'red'} block on the {second.color or 'green'} block'. "
                f"{supported()}"
            )
        colours = list(dict.fromkeys([*first.colors, *second.colors]))
        if len(colours) > 1:
            raise _several_colours(w, colours)
        raise PlanningError(f"Act on one object per command ({w.text!r}). {supported()}")
    if second.count is not None or first.count is not None:
        raise PlanningError(
            f"Put one block on one other block ({w.text!r}); to stack several blocks of one "
            f"colour say 'stack 3 red blocks'. {supported()}"
        )
    noun, colour = one_object_named(w, first)
    dest_noun = noun_of(second)
    if len(set(second.colors)) > 1:
        raise _several_colours(w, list(dict.fromkeys(second.colors)))
    if not second.colors:
        raise PlanningError(
            f"The command {w.text!r} does not say which {dest_noun} to put the {colour} "
            f"{noun} on: name its colour, one of: {', '.join(COLOR_NAMES)}."
        )
    if second.colors[0] == colour:
        raise PlanningError(
            f"The {noun} and the {dest_noun} it goes on are both {colour} ({w.text!r}); name "
            f"two colours, or say 'stack 2 {colour} blocks'. {supported()}"
        )
    if not _has_verb(w, Category.PLACE_ON):
        raise _no_verb(w, noun)
    if not {w.toks[i] for i in _verbs_of(w)} & PLACING:
        raise PlanningError(
            f"Say where to put the {colour} {noun} ({w.text!r}): e.g. 'put the {colour} "
            f"{noun} on the {second.colors[0]} {dest_noun}'. {supported()}"
        )
    spec = TaskSpec(
        category=Category.PLACE_ON,
        color=colour,
        objects=(object_phrase(first.kind or "cube", first.noun or "cube", colour),),
        destination=object_phrase(second.kind or "cube", second.noun or "cube", second.colors[0]),
    )
    return spec, _span(first) | _span(second)


register(PlaceOn())
