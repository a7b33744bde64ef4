"""push_to_target: push a coloured block along the table onto a flat coloured target square
(RLBench's slide_block_to_color_target).

Steps: APPROACH_BEHIND the block (on the side away from the target), CLOSE_GRIPPER, PUSH_TO
the target (straight down to the push height, then along the line from the block through the
target), RETRACT. The wrist keeps its yaw and the tool points straight down throughout: the push
direction need not follow the wrist. Risk MEDIUM: one object is moved (pushed, not grasped).
Units: metres, metres per second.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hammr.language.rules import (
    COLOR_NAMES,
    GRASPABLE,
    PlanningError,
    TaskSpec,
    _colour_of,
    _no_count,
    _one_object,
    _several_colours,
    _span,
    _Words,
    object_phrase,
    supported,
)
from hammr.plan import Category, Parameter, Plan, Primitive, RiskLevel, Step, format_quantity
from hammr.tasks.base import ParameterSpec, PlanningTask, SequenceState, raw_step
from hammr.tasks.registry import register
from hammr.tasks.shared import APPROACH_ALIASES, length

__all__ = ["SLIDE", "PushToTarget"]

P = Primitive

SLIDE = Category("slide")
"""The kind of pushing an object along the table to a target (a button press is
``Category.PRESS``, value ``"push"``)."""

_VERBS = frozenset(
    {"push", "pushing", "shove", "shoving", "slide", "sliding", "nudge", "nudging", "scoot"}
)
_TARGETS = frozenset({"target", "plane"})
"""Kinds a command may call the flat target square by ("target", "target square", "pad")."""
_SQUARE = "target square"
"""The perception noun of the flat target (``"green target square"``)."""


def _value(parameters: Mapping[str, Parameter], name: str) -> str:
    """``"push_speed = 5 cm/s"``."""
    p = parameters[name]
    return f"{name} = {format_quantity(p.value, p.unit)}"


class PushToTarget(PlanningTask):
    """Push a block chosen by colour along the table until its centre is on a flat target."""

    name = "push_to_target"
    category = SLIDE
    summary = "push a coloured block onto a flat target ('push the red block to the green target')"
    examples = (
        "push the red block to the green target",
        "slide the blue cube onto the yellow target",
    )
    order = 70
    model_hint = "push a coloured block along the table onto a flat coloured target square"
    destination_hint = '"COLOUR target square" (the flat target it is pushed onto)'
    parameters = (
        ParameterSpec(
            "approach_height",
            0.10,
            0.05,
            0.20,
            "Height of the tool centre above the block's top where it comes down behind it.",
            APPROACH_ALIASES,
        ),
        ParameterSpec(
            "push_standoff",
            0.03,
            0.015,
            0.08,
            "Gap between the closed fingers and the block's back face where the tool comes "
            "down behind it.",
            ("standoff", "push standoff", "standoff distance", "push distance behind"),
        ),
        ParameterSpec(
            "push_height",
            0.02,
            0.005,
            0.04,
            "Height of the fingertips above the table (the target square's top) while pushing: "
            "near a block's half height, so it slides rather than tips or wedges.",
            ("push height", "pushing height"),
        ),
        ParameterSpec(
            "push_speed",
            0.05,
            0.02,
            0.10,
            "Tool speed along the push, metres per second.",
            ("push speed", "pushing speed", "speed"),
            unit="m/s",
        ),
        ParameterSpec(
            "push_overshoot",
            0.005,
            0.0,
            0.02,
            "How far beyond the target's centre the block's centre is aimed along the push.",
            ("overshoot", "push overshoot"),
        ),
    )
    verbs = _VERBS
    roles = frozenset({"to", "on", "of", "particle"})
    particles = frozenset({"over", "along", "across"})
    object_kinds = frozenset({"cube"})
    destination_kinds = _TARGETS

    def claims(self, w: _Words) -> bool:
        verbs = {w.toks[i] for i, role in enumerate(w.roles) if role == "verb"}
        graspable = [m for m in w.mentions if m.kind in GRASPABLE]
        targets = [m for m in w.mentions if m.kind in _TARGETS]
        return len(graspable) == 1 and bool(targets) and bool(verbs & self.verbs)

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        block = next(m for m in w.mentions if m.kind in GRASPABLE)
        if block.kind != "cube":
            raise PlanningError(
                f"Only a block can be pushed to a target ({w.text!r}): a {block.noun} would "
                f"roll or tip. {supported()}"
            )
        targets = [m for m in w.mentions if m.kind in _TARGETS]
        if len(targets) > 1:
            raise PlanningError(f"Push the block to one target ({w.text!r}). {supported()}")
        target = targets[0]
        if len(set(target.colors)) > 1:
            raise _several_colours(w, list(dict.fromkeys(target.colors)))
        _no_count(w)
        _one_object(w)
        colour = _colour_of(w, block, "block")
        dest = _SQUARE if not target.colors else f"{target.colors[0]} {_SQUARE}"
        spec = TaskSpec(
            category=SLIDE,
            color=colour,
            objects=(object_phrase("cube", "cube", colour),),
            destination=dest,
        )
        return spec, _span(block) | _span(target)

    def mentioned_kinds(self, spec: TaskSpec) -> tuple[str, ...]:
        return tuple(sorted(_TARGETS))

    def canonical_destination(self, spec: TaskSpec) -> str | None:
        """``"<colour> target square"`` (or ``"target square"``) from the words a reading
        may give the flat target ("green target", "target square").

        Raises:
            PlanningError: the destination is not a flat target named by at most one colour.
        """
        words = (spec.destination or "").lower().split()
        colours = [c for c in words if c in COLOR_NAMES]
        rest = [t for t in words if t not in COLOR_NAMES]
        if len(colours) > 1 or rest not in (["target"], ["target", "square"], ["square"]):
            raise PlanningError(
                "A push_to_target task pushes the block onto a flat target named by at most "
                f"one colour, e.g. 'green target square', not {spec.destination!r}."
            )
        return f"{colours[0]} {_SQUARE}" if colours else _SQUARE

    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        obj, dest = spec.objects[0], spec.destination
        return [
            raw_step(P.APPROACH_BEHIND, obj, ("push_standoff", "approach_height")),
            raw_step(P.CLOSE_GRIPPER),
            raw_step(P.PUSH_TO, dest, ("push_height", "push_speed", "push_overshoot")),
            raw_step(P.RETRACT, None, ("approach_height",)),
        ]

    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        obj, dest, prim = spec.objects[0], spec.destination, step.primitive
        if prim is P.APPROACH_BEHIND:
            return (
                f"Move {length(parameters, 'approach_height')} above the {obj}'s top, "
                f"{length(parameters, 'push_standoff')} behind its face on the side away from "
                f"the {dest}, on the line through both centres: the tool comes down there "
                "without touching the block, and the wrist keeps its yaw."
            )
        if prim is P.CLOSE_GRIPPER:
            return (
                "Close the fingers with nothing between them, so they push as one blunt "
                f"paddle and cannot straddle or catch the {obj}."
            )
        if prim is P.PUSH_TO:
            return (
                f"Lower straight down until the fingertips are "
                f"{length(parameters, 'push_height')} above the table, then push the {obj} "
                f"along the line to the {dest} at {_value(parameters, 'push_speed')} until its "
                f"centre is {length(parameters, 'push_overshoot')} past the {dest}'s centre, "
                "and stop: slowly, so the block slides without tipping and stops with the tool; "
                "then draw back 1.5 cm along the line, clear of the block."
            )
        if prim is P.RETRACT:
            return (
                f"Rise straight up by {length(parameters, 'approach_height')}, off the {obj} "
                "without dragging it off the target."
            )
        raise AssertionError(f"push_to_target has no {prim.value} step")

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return (
            RiskLevel.MEDIUM,
            "One object is moved: the block is pushed along the table, not grasped, and can "
            "slide off the line, tip or knock a neighbour.",
        )

    def step_problem(self, spec: TaskSpec, state: SequenceState, step: Step) -> str | None:
        if step.primitive is P.APPROACH_BEHIND and step.target != spec.objects[0]:
            return f"must come down behind the {spec.objects[0]}, the block to push"
        if step.primitive is P.PUSH_TO and step.target != spec.destination:
            return f"must push to the {spec.destination}"
        return None

    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        if state.delivered < 1:
            return f"the plan must push the {spec.objects[0]} to the {spec.destination}"
        if state.pose != ("free", None):
            return f"the plan must end with the tool raised off the {spec.objects[0]} (RETRACT)"
        return None

    def describe(self, plan: Plan) -> str:
        return f"push the {plan.objects[0]} onto the {plan.destination}"

    def asks(self, parameters: Mapping[str, object]) -> tuple[tuple[str, str], ...]:
        colour = parameters.get("color", "")
        destination = str(parameters.get("destination", _SQUARE))
        return ((f"{colour} cube", "target"), (destination, "plane"))


register(PushToTarget())
