"""push_button: press a button chosen by colour until it switches (RLBench's PushButton).

Steps: CLOSE_GRIPPER, APPROACH_ABOVE the button, PRESS it, RETRACT. Risk LOW: nothing is
grasped or moved. Its kind keeps the value ``"push"`` that its plans have always held
(:data:`hammr.plan.Category.PRESS`). Units: metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hammr.language.rules import (
    VERBS,
    PlanningError,
    TaskSpec,
    _grasping,
    _has_verb,
    _no_count,
    _no_verb,
    _of_kind,
    _several_colours,
    _span,
    _verbs_of,
    _Words,
    object_phrase,
    supported,
)
from hammr.plan import Category, Parameter, RiskLevel, Step
from hammr.plan import Primitive as P
from hammr.tasks.base import ParameterSpec, PlanningTask, ReferenceFigures, SequenceState, raw_step
from hammr.tasks.registry import register
from hammr.tasks.shared import approach_spec, length, retract_reason

__all__ = ["PushButton"]


class PushButton(PlanningTask):
    """Press a button (chosen by its colour, or the light it switches) far enough to switch."""

    name = "push_button"
    category = Category.PRESS
    summary = "push a button ('push the maroon button')"
    examples = ("push the maroon button", "press the button to turn on the green light")
    order = 20
    description = "press the {object}"
    perceived = (("{color} button", "button"),)
    model_hint = "press a coloured button"
    reference = ReferenceFigures(15, 15, None)
    parameters = (
        approach_spec(
            0.10, 0.05, 0.15, "Height above the button's centre from which the press starts."
        ),
        ParameterSpec(
            "push_depth",
            0.005,
            0.001,
            0.007,
            "How far the tool pushes beyond first contact with the button's top: far enough "
            "for the button to switch.",
            ("push depth", "press depth", "pressing depth", "push", "press"),
        ),
        ParameterSpec(
            "press_limit",
            0.03,
            0.005,
            0.08,
            "Farthest the press may go beyond first contact. It stops sooner where the button "
            "bottoms out (the robot reports the move blocked), and counts when it went at "
            "least push_depth.",
            ("press limit", "press cap", "press travel", "maximum press depth"),
        ),
    )
    verbs = frozenset(
        {
            "push",
            "press",
            "tap",
            "hit",
            "click",
            "poke",
            "depress",
            "activate",
            "trigger",
            "punch",
            "toggle",
            "pushing",
            "pressing",
            "tapping",
            "hitting",
            "clicking",
            "poking",
            "toggling",
            "pushes",
            "presses",
            "taps",
            "release",
            "flip",
            "flick",
        }
    )
    roles = frozenset({"to", "of", "on", "particle", "manner"})
    table_anywhere = True
    particles = frozenset({"down", "on", "off", "up", "over"})
    object_kinds = frozenset({"button"})
    colour = "optional"

    def claims(self, w: _Words) -> bool:
        return any(m.kind in {"button", "light"} for m in w.mentions)

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        return _read(w)

    def uses_word(self, w: _Words, i: int) -> bool:
        return w.roles[i] == "verb" and VERBS[w.toks[i]] == frozenset({"light"})

    def mentioned_kinds(self, spec: TaskSpec) -> tuple[str, ...]:
        return ("light",)  # a light the button switches

    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        obj = spec.objects[0]
        return [
            raw_step(P.CLOSE_GRIPPER),
            raw_step(P.APPROACH_ABOVE, obj, ("approach_height",)),
            raw_step(P.PRESS, obj, ("push_depth", "press_limit")),
            raw_step(P.RETRACT, None, ("approach_height",)),
        ]

    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        obj, prim = spec.objects[0], step.primitive
        if prim is P.CLOSE_GRIPPER:
            return "Close the fingers so they press the button as one flat, stiff tip."
        if prim is P.APPROACH_ABOVE:
            return (
                f"Hold the closed fingers {length(parameters, 'approach_height')} above the "
                f"{obj}'s centre, so the press comes straight down onto the button and not onto "
                "its edge."
            )
        if prim is P.PRESS:
            return (
                f"Press straight down on the {obj}'s top, {length(parameters, 'push_depth')} "
                "beyond first contact, so the button travels far enough to switch. Where the "
                "button goes further, keep pressing until it bottoms out, at most "
                f"{length(parameters, 'press_limit')} beyond first contact."
            )
        if prim is P.RETRACT:
            return retract_reason(parameters, "the fingers leave the button and let it spring back")
        raise AssertionError(f"push_button has no {prim.value} step")

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return RiskLevel.LOW, "No object is grasped: the arm only presses a button."

    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        return None if state.pressed else f"the plan must PRESS the {spec.objects[0]}"


def _read(w: _Words) -> tuple[TaskSpec, set[int]]:
    if _grasping(w):
        raise PlanningError(f"A button is pressed, not picked up ({w.text!r}). {supported()}")
    buttons = _of_kind(w, {"button"})
    lights = _of_kind(w, {"light"})
    bases = [m for m in _of_kind(w, {"plane"}) if m.noun == "base"]
    if len(buttons) == 1 and len(bases) == 1 and bases[0].start > buttons[0].start:
        # "the button with the maroon base": the base's colour is the button's
        if buttons[0].colors and bases[0].colors:
            raise _several_colours(w, [*buttons[0].colors, *bases[0].colors])
        buttons[0].colors = list(bases[0].colors)
        buttons[0].end = max(buttons[0].end, bases[0].end)
        between = {w.toks[i] for i in range(buttons[0].end, bases[0].start)}
        if not between <= {"with", "the", "a", "its", "that", "has"}:
            raise PlanningError(f"Which button does {w.text!r} mean? {supported()}")
    if len(lights) > 1:
        raise PlanningError(f"Switch one light per command ({w.text!r}). {supported()}")
    button_colours = list(dict.fromkeys(c for m in buttons for c in m.colors))
    if len(buttons) > 1 or len(button_colours) > 1:
        if len(button_colours) > 1:
            raise _several_colours(w, button_colours)
        raise PlanningError(f"Press one button per command ({w.text!r}). {supported()}")
    light_verb = any(VERBS.get(w.toks[i]) == frozenset({"light"}) for i in _verbs_of(w))
    if not _has_verb(w, Category.PRESS) and not light_verb:
        raise _no_verb(w, "button")
    if not buttons and not light_verb:
        raise PlanningError(
            f"A light is switched by pressing its button ({w.text!r}): say 'press the button "
            f"to turn on the light'. {supported()}"
        )
    _no_count(w)
    colour = button_colours[0] if button_colours else None
    used: set[int] = set()
    for m in (*buttons, *lights):
        used |= _span(m)
    spec = TaskSpec(
        category=Category.PRESS, color=colour, objects=(object_phrase("button", "button", colour),)
    )
    return spec, used


register(PushButton())
