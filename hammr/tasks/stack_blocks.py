"""stack_blocks: stack 2-4 blocks of one colour on the target plane (RLBench's StackBlocks).

Steps: OPEN_GRIPPER, then per block (``stack_level`` 0, 1, ...) the grasp cycle, TRANSPORT_TO
and PLACE above the stack so far, OPEN_GRIPPER, RETRACT. Risk HIGH: several blocks, and the
stack's state carried between cycles. Units: metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hammr.language.rules import (
    GRASP_VERBS,
    GRASPABLE,
    LIFT_VERBS,
    PUT_VERBS,
    STACK_COUNTS,
    STACK_VERBS,
    PlanningError,
    TaskSpec,
    _colour_of,
    _has_verb,
    _in_mentions,
    _no_verb,
    _of_kind,
    _one_object,
    _several_colours,
    _span,
    _Words,
    stacking,
    supported,
)
from hammr.plan import Category, Parameter, RiskLevel, Step, format_length, place_height
from hammr.plan import Primitive as P
from hammr.tasks.base import ParameterSpec, PlanningTask, ReferenceFigures, SequenceState, raw_step
from hammr.tasks.registry import register
from hammr.tasks.shared import (
    drop_spec,
    grasp_cycle,
    grasp_parameters,
    grasp_reason,
    length,
    open_reason,
    retract_reason,
)

__all__ = ["StackBlocks"]


_COUNTS_TEXT = "2, 3 or 4"


class StackBlocks(PlanningTask):
    """Stack ``count`` blocks of one colour on the light-green target plane, one by one."""

    name = "stack_blocks"
    category = Category.STACK
    summary = "stack 2-4 blocks of one colour ('stack 3 green blocks')"
    examples = ("stack 2 red blocks", "place 2 of the red cubes on top of each other")
    order = 50
    description = "stack {count} x {object} on the {destination}"
    perceived = (("{color} cube", "target"), ("target plane", "plane"))
    model_hint = "stack 2 to 4 blocks of one colour on the target plane"
    reference = ReferenceFigures(13, 15, "placement instability")
    parameters = (
        *grasp_parameters(grasp=0.01),
        drop_spec(0.01, 0.0, 0.03, " Here: above the top of the stack, as measured."),
        ParameterSpec(
            "stack_clearance",
            0.0,
            0.0,
            0.02,
            "Extra height left above each block already on the stack, beyond the blocks' "
            "measured heights (perception measures each block; this is not the block size): "
            "raise it when the blocks settle higher than they measured.",
            (
                "stack clearance",
                "block clearance",
                "layer clearance",
                "stack spacing",
                "block spacing",
                "layer spacing",
                "spacing",
            ),
        ),
    )
    verbs = GRASP_VERBS | LIFT_VERBS | PUT_VERBS | STACK_VERBS | {"make", "create", "form"}
    roles = frozenset({"to", "of", "on", "particle"})
    loose_kinds = frozenset({"self", "structure", "table"})
    particles = frozenset({"up", "down", "out", "over", "go", "off"})
    object_kinds = frozenset({"cube"})
    destination = "target plane"
    destination_kinds = frozenset({"plane", "target", "zone"})
    destination_colours = frozenset({"green", "lime"})
    """Colours that may describe the stack's light-green target plane."""
    destination_kind = "plane"
    counts = STACK_COUNTS

    def claims(self, w: _Words) -> bool:
        graspable = [m for m in w.mentions if m.kind in GRASPABLE]
        return len(graspable) == 1 and stacking(w)

    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        return _read(w)

    def uses_word(self, w: _Words, i: int) -> bool:
        return w.roles[i] == "number" and _in_mentions(w, i)  # "stack 3 red blocks"

    def count_error(self, count: int) -> str:
        return f"A stack can have {_COUNTS_TEXT} blocks, not {count}."

    def mentioned_kinds(self, spec: TaskSpec) -> tuple[str, ...]:
        return ("target", "zone", "structure")

    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        obj, dest = spec.objects[0], spec.destination
        raw = [raw_step(P.OPEN_GRIPPER)]
        for level in range(spec.count):
            spacing = ("stack_clearance",) if level else ()
            raw += [
                *grasp_cycle(obj, level),
                raw_step(P.TRANSPORT_TO, dest, ("approach_height", *spacing), level),
                raw_step(P.PLACE, dest, ("drop_height", *spacing), level),
                raw_step(P.OPEN_GRIPPER, None, (), level),
                raw_step(P.RETRACT, None, ("approach_height",), level),
            ]
        return raw

    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        dest, prim, level = spec.destination, step.primitive, step.stack_level
        which = f" (block {level + 1} of {spec.count})"
        shared = grasp_reason(spec, step, parameters, which=which)
        if shared is not None:
            return shared
        if prim is P.OPEN_GRIPPER:
            return open_reason(spec, holding, "onto the stack")
        if prim is P.TRANSPORT_TO:
            extra = (
                f" plus the measured heights of the {level} block(s) already "
                f"stacked and {level} x {length(parameters, 'stack_clearance')} clearance"
                if level
                else ""
            )
            return (
                f"Carry the block to {length(parameters, 'approach_height')} above the "
                f"{dest}{extra}, so it passes over the stack without touching it."
            )
        if prim is P.PLACE:
            if level:
                height = place_height(parameters, step)
                extra = (
                    f" + {level} x {length(parameters, 'stack_clearance')} = "
                    f"{format_length(height)}"
                )
                return (
                    f"Lower the block until its underside is "
                    f"{length(parameters, 'drop_height')}{extra} above the top of the {level} "
                    f"block(s) already on the {dest} (their heights as perception measured "
                    "them), so it is let go close to its seat and neither bounces nor topples "
                    "the stack."
                )
            return (
                f"Lower the block until its underside is {length(parameters, 'drop_height')} "
                f"above the {dest} (its base), so it is let go close to its seat and neither "
                "bounces nor topples the stack."
            )
        if prim is P.RETRACT:
            return retract_reason(
                parameters, "the fingers leave the stack without dragging its top block"
            )
        raise AssertionError(f"stack_blocks has no {prim.value} step")

    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        return (
            RiskLevel.HIGH,
            f"{spec.count} blocks are grasped and placed in turn, and the stack's state must be "
            "tracked between cycles: one misplaced block can topple every block above it.",
        )

    def step_problem(self, spec: TaskSpec, state: SequenceState, step: Step) -> str | None:
        if step.primitive in {P.APPROACH_ABOVE, P.PLACE} and step.stack_level != state.delivered:
            return f"expects {step.stack_level} block(s) stacked, but {state.delivered} would be"
        return None

    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        if state.delivered != spec.count or state.holding:
            return f"the plan must place {spec.count} blocks on the {spec.destination} and let go"
        return None


def _read(w: _Words) -> tuple[TaskSpec, set[int]]:
    blocks = _of_kind(w, set(GRASPABLE))
    if any(m.kind == "shape" for m in blocks):
        raise PlanningError(f"Only blocks can be stacked ({w.text!r}). {supported()}")
    block = blocks[0]
    places = _of_kind(w, {"plane", "target", "zone"})
    if _of_kind(w, {"bin"}):
        raise PlanningError(f"Only the rubbish goes into the bin ({w.text!r}). {supported()}")
    if len(places) > 1:
        raise PlanningError(f"Give one destination ({w.text!r}). {supported()}")
    place_colours = [c for p in places for c in p.colors if c not in {"green", "lime"}]
    colours = list(dict.fromkeys([*block.colors, *place_colours]))
    if len(colours) > 1:
        raise _several_colours(w, colours)
    _one_object(w)
    colour = _colour_of(w, block, "blocks")
    numbers = [m.count for m in w.mentions if m.count is not None]
    loose = [i for i, r in enumerate(w.roles) if r == "number" and not _in_mentions(w, i)]
    if len(numbers) != 1 or loose:
        raise PlanningError(
            f"Say how many {colour} blocks to stack, once ({w.text!r}): {_COUNTS_TEXT}; e.g. "
            f"'stack 3 {colour} blocks'."
        )
    if not _has_verb(w, Category.STACK):
        raise _no_verb(w, "blocks")
    value = numbers[0]
    assert value is not None
    if value != int(value) or int(value) not in STACK_COUNTS:
        raise PlanningError(
            f"A stack can have {_COUNTS_TEXT} blocks; the command asks for {value:g}."
        )
    used = _span(block)
    for p in places:
        used |= _span(p)
    spec = TaskSpec(
        category=Category.STACK,
        color=colour,
        count=int(value),
        objects=(f"{colour} cube",),
        destination="target plane",
    )
    return spec, used


register(StackBlocks())
