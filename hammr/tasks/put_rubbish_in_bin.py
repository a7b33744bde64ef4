"""put_rubbish_in_bin: grasp the rubbish and drop it into the bin (RLBench's PutRubbishInBin).

Steps: OPEN_GRIPPER, the grasp cycle, TRANSPORT_TO the bin, PLACE, OPEN_GRIPPER, RETRACT. Risk
MEDIUM: one object is grasped and carried over the rim. The rubbish is chosen by what it is,
never by colour. Units: metres.
"""

from __future__ import annotations

from collections.abc import Mapping

from hammr.language.rules import (
    CARRY_VERBS,
    GRASP_VERBS,
    PUT_VERBS,
    VERBS,
    CommandNotUnderstood,
    PlanningError,
    TaskSpec,
    _of_kind,
    _reading,
    _span,
    _verbs_of,
    _Words,
    supported,
)
from hammr.plan import Category, Parameter, RiskLevel
from hammr.tasks.base import ReferenceFigures
from hammr.tasks.registry import register
from hammr.tasks.shared import (
    PutDownTask,
    drop_spec,
    grasp_parameters,
    length,
)

__all__ = ["PutRubbishInBin"]


class PutRubbishInBin(PutDownTask):
    """Put the one piece of rubbish (among tomatoes) into the bin."""

    name = "put_rubbish_in_bin"
    category = Category.PICK_AND_PLACE
    summary = "put the rubbish in the bin ('put rubbish in bin')"
    examples = ("put rubbish in bin", "throw the rubbish away")
    order = 40
    description = "pick up the {object} and put it in the {destination}"
    perceived = (("rubbish", "rubbish"), ("bin", "bin"))
    model_hint = "put the rubbish into the bin"
    reference = ReferenceFigures(12, 15, "perception noise")
    parameters = (
        *grasp_parameters(
            lift=(0.25, 0.20, 0.35), lift_extra=" Here: the held object must clear the bin's rim."
        ),
        drop_spec(0.10, 0.05, 0.15, " Here: above the bin's rim."),
    )
    verbs = (
        GRASP_VERBS
        | CARRY_VERBS
        | PUT_VERBS
        | {
            "throw",
            "toss",
            "dispose",
            "discard",
            "dump",
            "chuck",
            "bin",
            "clean",
            "tidy",
            "rid",
            "leave",
            "leaving",
            "remove",
            "throwing",
        }
    )
    roles = frozenset({"to", "of", "particle", "on"})
    particles = frozenset({"up", "away", "out", "over", "down", "off", "go"})
    object_kinds = frozenset({"rubbish"})
    destination = "bin"
    destination_kinds = frozenset({"bin"})
    destination_kind = "bin"
    ignored_colours = frozenset({"silver"})
    colour = "none"
    release_to = "into"
    rests = "into"
    lifted = "rises above the bin's rim before moving sideways"

    def claims(self, w: _Words) -> bool:
        return any(m.kind == "rubbish" for m in w.mentions)

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        return _read(w)

    def uses_word(self, w: _Words, i: int) -> bool:
        return w.roles[i] == "verb" and w.toks[i] == "rid"  # "get rid of"

    def colourless_error(self) -> str:
        return "The rubbish has no colour to choose by; color must be None."

    def carry_reason(self, spec: TaskSpec, parameters: Mapping[str, Parameter]) -> str:
        return (
            f"Carry the {spec.objects[0]} to {length(parameters, 'approach_height')} above the "
            f"{spec.destination}'s rim, so it passes over the rim without touching it."
        )

    def place_reason(self, spec: TaskSpec, parameters: Mapping[str, Parameter]) -> str:
        return (
            f"Lower the {spec.objects[0]} until it hangs {length(parameters, 'drop_height')} "
            f"above the {spec.destination}'s rim, so it falls inside and does not bounce off "
            "the rim."
        )

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return (
            RiskLevel.MEDIUM,
            "One object is grasped by friction and carried over the bin's rim: a slip can drop "
            "it outside the bin.",
        )


def _read(w: _Words) -> tuple[TaskSpec, set[int]]:
    rubbish = _of_kind(w, {"rubbish"})
    bins = _of_kind(w, {"bin"})
    colours = [c for m in rubbish for c in m.colors if c != "silver"]
    if colours or any(m.colors for m in bins):
        raise PlanningError(
            f"The rubbish is chosen by what it is, not by colour ({w.text!r}); say 'put the "
            "rubbish in the bin'."
        )
    before_bin = (
        [w.toks[i] for i in range(bins[0].start) if w.roles[i] != "determiner"] if bins else []
    )
    if before_bin and before_bin[-1] in {"of", "from", "out", "off"}:
        raise PlanningError(
            f"The rubbish only goes into the bin ({w.text!r}); say 'put the rubbish in the "
            f"bin'. {supported()}"
        )
    if bins and bins[0].start < rubbish[0].start:
        raise PlanningError(
            f"Only the rubbish goes into the bin ({w.text!r}); say 'put the rubbish in the "
            f"bin'. {supported()}"
        )
    if len(rubbish) > 1 and not (len(rubbish) == 2 and bins == []):
        raise PlanningError(f"There is one piece of rubbish ({w.text!r}). {supported()}")
    if any(m.count is not None for m in w.mentions) or "number" in w.roles:
        raise PlanningError(f"There is one piece of rubbish; give no number ({w.text!r}).")
    verbs = [w.toks[i] for i in _verbs_of(w)]
    dispose = any(VERBS.get(v) == frozenset({"pick_and_place"}) or v == "rid" for v in verbs)
    if not verbs:
        raise CommandNotUnderstood(
            f"Could not tell what to do with the rubbish in {w.text!r}. {supported()}",
            _reading(w),
        )
    if not bins and not dispose:
        raise PlanningError(
            f"Say where the rubbish goes ({w.text!r}): e.g. 'put the rubbish in the bin'."
        )
    used: set[int] = set()
    for m in (*rubbish, *bins):
        used |= _span(m)
    spec = TaskSpec(
        category=Category.PICK_AND_PLACE, color=None, objects=("rubbish",), destination="bin"
    )
    return spec, used


register(PutRubbishInBin())
