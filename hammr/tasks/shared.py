"""What several tasks share: the grasp cycle's steps and reasons, the parameters' words, and
:class:`PutDownTask`, the task that carries one object to a destination and lets it go there.

Units: metres. The geometry of every primitive is documented in :mod:`hammr.plan`.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, ClassVar

from hammr.language.rules import _colour_of, _no_count, _one_object
from hammr.plan import Parameter, Primitive, Step, format_length
from hammr.tasks.base import ParameterSpec, PlanningTask, SequenceState, raw_step

if TYPE_CHECKING:
    from hammr.language.reading import _Mention, _Words
    from hammr.language.spec import TaskSpec

__all__ = [
    "APPROACH",
    "APPROACH_ALIASES",
    "DROP",
    "DROP_ALIASES",
    "GRASP",
    "GRASP_ALIASES",
    "LIFT",
    "LIFT_ALIASES",
    "LIFT_CLEARS",
    "PutDownTask",
    "approach_spec",
    "drop_spec",
    "grasp_cycle",
    "grasp_parameters",
    "grasp_reason",
    "grasp_spec",
    "length",
    "lift_spec",
    "noun_of",
    "one_object_named",
    "open_reason",
    "put_down_steps",
    "released_problem",
    "retract_reason",
]

P = Primitive

APPROACH = "Height of the tool centre above the object's centre before the vertical descent."
GRASP = "How far below the object's top face the fingers close."
LIFT = (
    "How far the tool rises after the grasp (back along its way in: straight up after a "
    "vertical descent), before moving sideways."
)
DROP = "Gap between the held object's underside and the destination's top when released."

LIFT_CLEARS = "clears the table and its neighbours before any sideways move"
"""What the lift does for the held object, in a LIFT step's reason, unless a task says more."""

APPROACH_ALIASES = ("approach height", "approach distance", "hover height", "approach", "hover")
GRASP_ALIASES = ("grasp offset", "grasp depth", "grip offset", "grip depth", "grasp", "grip")
LIFT_ALIASES = ("lift height", "lift distance", "lifting height", "lift")
DROP_ALIASES = (
    "bin drop height",
    "drop height",
    "release height",
    "place height",
    "placing height",
    "drop distance",
    "drop",
)


def approach_spec(default: float, low: float, high: float, description: str) -> ParameterSpec:
    """``approach_height`` with its edit words."""
    return ParameterSpec("approach_height", default, low, high, description, APPROACH_ALIASES)


def grasp_spec(default: float = 0.015) -> ParameterSpec:
    """``grasp_offset``, 0.01-0.03 m."""
    return ParameterSpec("grasp_offset", default, 0.01, 0.03, GRASP, GRASP_ALIASES)


def lift_spec(default: float, low: float, high: float, extra: str = "") -> ParameterSpec:
    """``lift_height``; ``extra`` adds this task's reason to the shared description."""
    return ParameterSpec("lift_height", default, low, high, LIFT + extra, LIFT_ALIASES)


def drop_spec(default: float, low: float, high: float, extra: str) -> ParameterSpec:
    """``drop_height``; ``extra`` says what the gap is measured to here."""
    return ParameterSpec("drop_height", default, low, high, DROP + extra, DROP_ALIASES)


def grasp_parameters(
    grasp: float = 0.015,
    lift: tuple[float, float, float] = (0.10, 0.05, 0.20),
    lift_extra: str = "",
) -> tuple[ParameterSpec, ParameterSpec, ParameterSpec]:
    """The grasp cycle's parameters: ``approach_height`` (0.15 m, 0.10-0.20 m), ``grasp_offset``
    (``grasp`` m) and ``lift_height`` (``lift``: default, min, max, m; ``extra``: why here)."""
    return (
        approach_spec(0.15, 0.10, 0.20, APPROACH),
        grasp_spec(grasp),
        lift_spec(*lift, lift_extra),
    )


def length(parameters: Mapping[str, Parameter], name: str) -> str:
    """``"approach_height = 15 cm"``."""
    return f"{name} = {format_length(parameters[name].value)}"


def grasp_cycle(obj: str, level: int = 0) -> list[Step]:
    """APPROACH_ABOVE, DESCEND_TO_GRASP, CLOSE_GRIPPER and LIFT of ``obj``."""
    return [
        raw_step(P.APPROACH_ABOVE, obj, ("approach_height",), level),
        raw_step(P.DESCEND_TO_GRASP, obj, ("grasp_offset",), level),
        raw_step(P.CLOSE_GRIPPER, None, (), level),
        raw_step(P.LIFT, None, ("lift_height",), level),
    ]


def grasp_reason(
    spec: TaskSpec,
    step: Step,
    params: Mapping[str, Parameter],
    *,
    which: str = "",
    lift: str = LIFT_CLEARS,
) -> str | None:
    """The reason of a grasp cycle's step (``which``: "(block 2 of 3)"), of the OPEN_GRIPPER
    before it, or ``None`` for any other step."""
    obj = spec.objects[0]
    prim = step.primitive
    if prim is P.APPROACH_ABOVE:
        return (
            f"Move {length(params, 'approach_height')} above the {obj}'s centre{which} and turn "
            "the gripper to the block's yaw, so the descent is vertical, the fingers straddle "
            "it square-on and clear its neighbours."
        )
    if prim is P.DESCEND_TO_GRASP:
        return (
            f"Lower the open fingers straight down until the tool is "
            f"{length(params, 'grasp_offset')} below the {obj}'s top face{which}: deep enough "
            "for the pads to hold it by friction, high enough that the fingertips stay off "
            "the table."
        )
    if prim is P.CLOSE_GRIPPER:
        return (
            f"Close the gripper on the {obj}{which}; it is held by friction alone, and the "
            "measured finger gap tells whether the grasp succeeded."
        )
    if prim is P.LIFT:
        return (
            f"Lift by {length(params, 'lift_height')}, back along the way in (straight up "
            f"after a vertical descent), so the {obj} {lift}."
        )
    return None


def open_reason(spec: TaskSpec, holding: bool, where: str) -> str:
    """OPEN_GRIPPER: release the held object ``where`` ("into the bin"), or open before the
    approach."""
    obj = spec.objects[0]
    if holding:
        return f"Open the gripper to release the {obj} {where}."
    return (
        f"Open the gripper fully before approaching, so the fingers can straddle the {obj} "
        "without pushing it."
    )


def retract_reason(params: Mapping[str, Parameter], what: str) -> str:
    """RETRACT: rise back along the way in, so ``what`` happens."""
    return (
        f"Rise by {length(params, 'approach_height')}, back along the way in (straight up "
        f"after a vertical descent or a place), so {what}."
    )


def noun_of(mention: _Mention) -> str:
    """What a refusal calls an object: "block" for a cube, else its noun ("object" if none)."""
    return "block" if mention.kind == "cube" else mention.noun or "object"


def one_object_named(w: _Words, mention: _Mention) -> tuple[str, str]:
    """The noun and colour of the one object ``mention`` a command acts on (``("block",
    "red")``).

    Raises:
        PlanningError: the command gives a number, names a second object, or gives the object
            no single colour.
    """
    _no_count(w)
    _one_object(w)
    noun = noun_of(mention)
    return noun, _colour_of(w, mention, noun)


def put_down_steps(spec: TaskSpec) -> list[Step]:
    """OPEN_GRIPPER, the grasp cycle, TRANSPORT_TO and PLACE at the destination,
    OPEN_GRIPPER, RETRACT: the steps of a task that puts one object down somewhere."""
    obj, dest = spec.objects[0], spec.destination
    return [
        raw_step(P.OPEN_GRIPPER),
        *grasp_cycle(obj),
        raw_step(P.TRANSPORT_TO, dest, ("approach_height",)),
        raw_step(P.PLACE, dest, ("drop_height",)),
        raw_step(P.OPEN_GRIPPER),
        raw_step(P.RETRACT, None, ("approach_height",)),
    ]


def released_problem(spec: TaskSpec, state: SequenceState, where: str) -> str | None:
    """The goal of a task that puts one object down: released, nothing held."""
    if state.delivered < 1 or state.holding:
        return f"the plan must release the {spec.objects[0]} {where} the {spec.destination}"
    return None


class PutDownTask(PlanningTask):
    """A task that grasps one object, carries it to its destination and lets it go there.

    Its steps are :func:`put_down_steps`, its goal :func:`released_problem`; a subclass says
    where the object is let go (:attr:`release_to`, :attr:`rests`), what the lift is for
    (:attr:`lifted`) and why the carry and the
    place are as they are (:meth:`carry_reason`, :meth:`place_reason`). Units: metres.
    """

    release_to: ClassVar[str]
    """The OPEN_GRIPPER step's preposition ("into": "release the rubbish into the bin")."""
    rests: ClassVar[str]
    """The goal's preposition ("on": "the plan must release the red cube on the green cube")."""
    lifted: ClassVar[str] = LIFT_CLEARS
    """What the lift does for the held object, in the LIFT step's reason."""

    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        return put_down_steps(spec)

    @abstractmethod
    def carry_reason(self, spec: TaskSpec, parameters: Mapping[str, Parameter]) -> str:
        """Why the TRANSPORT_TO step goes where it goes."""

    @abstractmethod
    def place_reason(self, spec: TaskSpec, parameters: Mapping[str, Parameter]) -> str:
        """Why the PLACE step lowers the object as far as it does."""

    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        prim = step.primitive
        shared = grasp_reason(spec, step, parameters, lift=self.lifted)
        if shared is not None:
            return shared
        if prim is P.OPEN_GRIPPER:
            return open_reason(spec, holding, f"{self.release_to} the {spec.destination}")
        if prim is P.TRANSPORT_TO:
            return self.carry_reason(spec, parameters)
        if prim is P.PLACE:
            return self.place_reason(spec, parameters)
        if prim is P.RETRACT:
            return retract_reason(
                parameters, f"the fingers leave the {spec.objects[0]} without dragging it"
            )
        raise AssertionError(f"{self.name} has no {prim.value} step")

    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        return released_problem(spec, state, self.rests)
