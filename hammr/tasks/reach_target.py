"""reach_target: move the tool centre into a coloured target sphere (RLBench's ReachTarget).

Steps: APPROACH_ABOVE the sphere, MOVE_TO its centre. Risk LOW: nothing is grasped. Units:
metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hammr.language.rules import (
    CARRY_VERBS,
    GRASPABLE,
    PLACING,
    PlanningError,
    TaskSpec,
    _colour_of,
    _grasping,
    _has_verb,
    _no_count,
    _no_verb,
    _of_kind,
    _placing,
    _several_colours,
    _span,
    _verbs_of,
    _Words,
    supported,
)
from hammr.plan import Category, Parameter, RiskLevel, Step
from hammr.plan import Primitive as P
from hammr.tasks.base import PlanningTask, ReferenceFigures, SequenceState, raw_step
from hammr.tasks.registry import register
from hammr.tasks.shared import approach_spec, length

__all__ = ["ReachTarget"]


class ReachTarget(PlanningTask):
    """Move the tool centre onto a sphere chosen by colour, among distractor spheres."""

    name = "reach_target"
    category = Category.REACH
    summary = "reach a coloured target sphere ('reach the red target')"
    examples = ("reach the red target", "move the gripper to the navy target")
    order = 10
    description = "move the tool to the {object}"
    perceived = (("{color} sphere", "target"),)
    model_hint = "move the gripper to a coloured target sphere"
    reference = ReferenceFigures(15, 15, None)
    parameters = (
        approach_spec(
            0.10,
            0.05,
            0.15,
            "Height above the target sphere's centre from which the tool moves onto it.",
        ),
    )
    verbs = CARRY_VERBS | {
        "reach",
        "touch",
        "approach",
        "navigate",
        "head",
        "point",
        "hover",
        "reaching",
        "position",
        "touching",
        "go",
        "goes",
    }
    roles = frozenset({"to", "of", "particle", "manner", "near"})
    table_anywhere = True
    particles = frozenset({"over", "up", "out"})
    object_kinds = frozenset({"sphere", "target"})

    def claims(self, w: _Words) -> bool:
        kinds = {m.kind for m in w.mentions}
        graspable = kinds & GRASPABLE
        coloured_zone = any(m.kind == "zone" and m.colors for m in w.mentions)
        return "sphere" in kinds or (
            ("target" in kinds or coloured_zone) and not graspable and "rubbish" not in kinds
        )

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        return _read(w)

    def mentioned_kinds(self, spec: TaskSpec) -> tuple[str, ...]:
        return ("target",)  # "the red target" names the sphere

    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        obj = spec.objects[0]
        return [raw_step(P.APPROACH_ABOVE, obj, ("approach_height",)), raw_step(P.MOVE_TO, obj)]

    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        obj = spec.objects[0]
        if step.primitive is P.APPROACH_ABOVE:
            return (
                f"Bring the tool centre {length(parameters, 'approach_height')} above the "
                f"{obj}'s centre first, so the final move onto it is short and vertical and "
                "does not sweep through the distractor spheres."
            )
        if step.primitive is P.MOVE_TO:
            return (
                f"Move the tool centre onto the {obj}'s centre, where perception located it: "
                "the task succeeds when the tool centre is inside the target."
            )
        raise AssertionError(f"reach_target has no {step.primitive.value} step")

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return RiskLevel.LOW, "No object is grasped: the arm only moves its tool to a target."

    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        obj = spec.objects[0]
        if state.pose != ("at", obj):
            return f"the plan must end with MOVE_TO({obj}) to reach it"
        return None


def _read(w: _Words) -> tuple[TaskSpec, set[int]]:
    if _grasping(w):
        raise PlanningError(
            f"Target spheres are only reached, not grasped ({w.text!r}); say 'reach the red "
            f"target'. {supported()}"
        )
    targets = _of_kind(w, {"sphere", "target"}) + [m for m in _of_kind(w, {"zone"}) if m.colors]
    places = [m for m in _of_kind(w, {"zone"}) if not m.colors]  # "the location of"
    if len(targets) == 2 and places:
        raise PlanningError(f"Reach one target per command ({w.text!r}). {supported()}")
    targets.sort(key=lambda m: m.start)
    colours = list(dict.fromkeys(c for m in targets for c in m.colors))
    if len(targets) > 1 and len(colours) > 1:
        raise _several_colours(w, colours)
    if len(targets) > 1:
        raise PlanningError(f"Reach one target per command ({w.text!r}). {supported()}")
    colour = _colour_of(w, targets[0], "target")
    _no_count(w)
    own = bool(_of_kind(w, {"self"}))  # "put the gripper on the red target"
    if not _has_verb(w, Category.REACH) and not (own and _placing(w)):
        raise _no_verb(w, "target")
    spec = TaskSpec(category=Category.REACH, color=colour, objects=(f"{colour} sphere",))
    used = _span(targets[0])
    for m in places:
        used |= _span(m)
    if own:
        used |= {i for i in _verbs_of(w) if w.toks[i] in PLACING}
        used |= {i for i, r in enumerate(w.roles) if r == "on"}
    return spec, used


register(ReachTarget())
