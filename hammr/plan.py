"""The data of a plan: what the robot will do, why, how risky it is, and what may be adjusted.

Everything here is a frozen pydantic model with a JSON round trip. A :class:`Plan` carries a
SHA-256 ``digest`` of all its content except ``metadata`` (which records how the plan was made,
e.g. language-model calls); the approval gate seals that digest and the executor re-checks it.

Units and frames: lengths in metres; step targets are symbolic perception phrases (``"red
cube"``), resolved to positions in the robot base frame (z up) only at execution time.

Step semantics (positions relative to the perceived object, base frame, z up)::

    OPEN_GRIPPER      open the fingers fully (no arm motion)
    CLOSE_GRIPPER     close the fingers (no arm motion); after DESCEND_TO_GRASP this grasps
    APPROACH_ABOVE    tool centre to the target's centre + approach_height, gripper yawed to the
                      target's yaw
    DESCEND_TO_GRASP  tool straight down to grasp_offset below the target's top face
    LIFT              tool up by lift_height, back along the approach it came in on (straight
                      up after a vertical descent)
    TRANSPORT_TO      carry the held object above the destination: approach_height above the
                      destination's top (stack: above the stack of stack_level blocks, i.e.
                      + their measured heights + stack_level * stack_clearance); for the lift
                      target, to the zone's centre
    PLACE             lower the held object until its underside is drop_height above the
                      destination's top face (stack: above the top of the stack, i.e. + the
                      measured heights of the stack_level blocks under it + stack_level *
                      stack_clearance)
    PRESS             tool straight down onto the target's top face and on beyond contact until the
                      button stops it (a blocked move), at most press_limit beyond contact; it
                      counts when it went at least push_depth
    MOVE_TO           tool centre to the target's centre
    RETRACT           tool up by approach_height, back along the approach after a press
                      (straight up after a vertical press, a place or a release)
    APPROACH_BEHIND   tool centre above the start of a push: push_standoff behind the target
                      object's face on the side away from the plan's destination, on the line
                      from the object's centre through the destination's centre,
                      approach_height above the object's top; the tool's yaw is kept
    PUSH_TO           tool straight down until the fingertips are push_height above the table
                      (the destination's top face), then along that line at push_speed until
                      the pushed object's centre would be push_overshoot beyond the
                      destination's centre, then 1.5 cm back along the line, clear of the
                      object; the object is pushed, never grasped
"""

from __future__ import annotations

import enum
import hashlib
import json
import math
from collections.abc import Iterator, Mapping
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PlainSerializer,
    field_validator,
    model_validator,
)

from hammr.category import Category
from hammr.errors import InvalidInputError

__all__ = [
    "Category",
    "FrozenMapping",
    "Parameter",
    "Plan",
    "Primitive",
    "RecordedOp",
    "Revision",
    "RiskLevel",
    "Step",
    "TaskName",
    "format_length",
    "format_quantity",
    "place_height",
]

TaskName = str
"""A registered task's name (``hammr.tasks``), which the robot side uses too: ``"reach_target"``."""


class RiskLevel(enum.Enum):
    """How much can go wrong: LOW < MEDIUM < HIGH (ordered; compare with ``<``, ``<=``)."""

    LOW = "low"
    MEDIUM = "medium"
    HIGH = "high"

    @property
    def rank(self) -> int:
        """0 for LOW, 1 for MEDIUM, 2 for HIGH."""
        return _RISK_RANK[self.value]

    def __lt__(self, other: object) -> bool:
        if not isinstance(other, RiskLevel):
            return NotImplemented
        return self.rank < other.rank

    def __le__(self, other: object) -> bool:
        if not isinstance(other, RiskLevel):
            return NotImplemented
        return self.rank <= other.rank

    def __gt__(self, other: object) -> bool:
        if not isinstance(other, RiskLevel):
            return NotImplemented
        return self.rank > other.rank

    def __ge__(self, other: object) -> bool:
        if not isinstance(other, RiskLevel):
            return NotImplemented
        return self.rank >= other.rank


_RISK_RANK = {"low": 0, "medium": 1, "high": 2}


class Primitive(str, enum.Enum):
    """One motion or gripper action; see the module docstring for its exact geometry."""

    OPEN_GRIPPER = "OPEN_GRIPPER"
    CLOSE_GRIPPER = "CLOSE_GRIPPER"
    APPROACH_ABOVE = "APPROACH_ABOVE"
    DESCEND_TO_GRASP = "DESCEND_TO_GRASP"
    LIFT = "LIFT"
    TRANSPORT_TO = "TRANSPORT_TO"
    PLACE = "PLACE"
    PRESS = "PRESS"
    MOVE_TO = "MOVE_TO"
    RETRACT = "RETRACT"
    APPROACH_BEHIND = "APPROACH_BEHIND"
    PUSH_TO = "PUSH_TO"


class FrozenMapping(Mapping[str, Any]):
    """A read-only, copyable, picklable mapping (used for ``Plan.parameters``)."""

    __slots__ = ("_data",)
    _data: dict[str, Any]

    def __init__(self, data: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_data", dict(data))

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("FrozenMapping is read-only")

    def __repr__(self) -> str:
        return f"FrozenMapping({self._data!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenMapping, (self._data,))


def _freeze(value: Mapping[str, Any]) -> FrozenMapping:
    return FrozenMapping(value)


def _thaw(value: Mapping[str, Any]) -> dict[str, Any]:
    return dict(value)


_MODEL = ConfigDict(frozen=True, extra="forbid")

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=64)]


class Parameter(BaseModel):
    """An adjustable number of a plan, always in SI units.

    Attributes:
        name: snake_case identifier (``"approach_height"``).
        value: current value, ``unit`` units, within ``[min, max]``.
        unit: ``"m"`` (metres) or ``"m/s"`` (a speed, metres per second).
        min, max: the allowed range, inclusive.
        default: the template's value, restored by a "reset parameters" edit.
        description: what the number means physically.
    """

    model_config = _MODEL

    name: Name
    value: float
    unit: Literal["m", "m/s"] = "m"
    min: float
    max: float
    default: float
    description: str = Field(min_length=1)

    @model_validator(mode="after")
    def _check_range(self) -> Parameter:
        numbers = (self.value, self.min, self.max, self.default)
        if not all(math.isfinite(x) for x in numbers):
            raise ValueError(f"parameter {self.name}: value, min, max and default must be finite")
        if not self.min <= self.max:
            raise ValueError(f"parameter {self.name}: min {self.min} exceeds max {self.max}")
        for label, x in (("value", self.value), ("default", self.default)):
            if not self.min <= x <= self.max:
                raise ValueError(
                    f"parameter {self.name}: {label} {x} {self.unit} is outside its range "
                    f"{self.min}-{self.max} {self.unit}"
                )
        return self

    def describe_range(self) -> str:
        """``"0.10-0.20 m (10-20 cm)"``; a speed ``"0.02-0.1 m/s (2 cm/s to 10 cm/s)"``."""
        low, high = format_quantity(self.min, self.unit), format_quantity(self.max, self.unit)
        return f"{self.min:g}-{self.max:g} {self.unit} ({low} to {high})"


class Step(BaseModel):
    """One primitive of a plan.

    Attributes:
        index: 1-based position in ``Plan.steps``.
        primitive: the motion or gripper action.
        target: the object or destination phrase it acts on (one of ``Plan.objects`` or
            ``Plan.destination``), or ``None`` for actions without one (gripper, LIFT, RETRACT).
        parameters: names of the plan parameters it uses.
        justification: why this step, naming its parameters and their physical reason.
        gripper_after: the gripper state expected after the step, ``None`` while unknown.
        stack_level: in a stack plan, how many blocks were stacked before this step's
            grasp-place cycle began (0 for the first cycle): the cycle handles the
            ``stack_level + 1``-th block of the target colour, and its TRANSPORT_TO / PLACE
            heights add the measured heights of the blocks already stacked and
            ``stack_level * stack_clearance``. 0 in every other plan.
    """

    model_config = _MODEL

    index: int = Field(ge=1)
    primitive: Primitive
    target: str | None = None
    parameters: tuple[Name, ...] = ()
    justification: str = Field(min_length=1, max_length=600)
    gripper_after: Literal["open", "closed"] | None = None
    stack_level: int = Field(default=0, ge=0)


class RecordedOp(BaseModel):
    """One edit operation exactly as it was applied, so that the edit can be replayed.

    The fields of :class:`hammr.language.ParameterEdit` (``kind="parameter"``: ``parameter``,
    ``op`` set / increase / decrease, ``value`` in ``unit``) or :class:`hammr.language.StepEdit`
    (``kind="step"``: ``op`` remove / reset_parameters, ``step`` 1-based or ``None``). The
    approval gate replays them on the template's plan and refuses a plan they do not rebuild.
    """

    model_config = _MODEL

    kind: Literal["parameter", "step"]
    op: Literal["set", "increase", "decrease", "remove", "reset_parameters"]
    parameter: str | None = None
    value: float | None = Field(default=None, allow_inf_nan=False)
    unit: Literal["m", "cm", "mm", "m/s", "cm/s", "mm/s"] | None = None
    step: int | None = None


class Revision(BaseModel):
    """One entry of a plan's edit history.

    Attributes:
        version: the plan version this edit produced (2 for the first edit).
        request: the edit request in the user's words.
        changes: one sentence per change applied (``"grasp_offset: 0.015 m -> 0.02 m"``).
        interpreted_by: ``"rules"`` or ``"llm:<model>"``.
        ops: the edit operations applied, in order (what the approval gate replays).
    """

    model_config = _MODEL

    version: int = Field(ge=2)
    request: str
    changes: tuple[str, ...] = Field(min_length=1)
    interpreted_by: str
    ops: tuple[RecordedOp, ...] = ()


class Plan(BaseModel):
    """An explainable plan awaiting approval.

    Build plans with :class:`hammr.planner.Planner`; change them only with
    ``Planner.edit`` (which returns a new plan). ``digest`` is the SHA-256 hex of every field
    except ``digest`` and ``metadata``; it is computed on construction, and a plan whose given
    digest does not match its content fails validation.
    """

    model_config = _MODEL

    command: str
    category: Category
    color: str | None
    count: int = Field(ge=1)
    objects: tuple[str, ...] = Field(min_length=1)
    destination: str | None
    task: TaskName
    steps: tuple[Step, ...] = Field(min_length=1)
    risk: RiskLevel
    risk_reason: str = Field(min_length=1)
    parameters: Annotated[
        Mapping[str, Parameter],
        AfterValidator(_freeze),
        PlainSerializer(_thaw, return_type=dict[str, Parameter]),
    ] = Field(default_factory=lambda: FrozenMapping({}))
    history: tuple[Revision, ...] = ()
    version: int = Field(default=1, ge=1)
    digest: str = ""
    metadata: Mapping[str, Any] = Field(default_factory=dict)

    @field_validator("digest")
    @classmethod
    def _digest_form(cls, value: str) -> str:
        if value and (len(value) != 64 or any(c not in "0123456789abcdef" for c in value)):
            raise ValueError("digest must be 64 lowercase hex characters, or empty to compute it")
        return value

    @model_validator(mode="after")
    def _check(self) -> Plan:
        _check_task(self.task, self.category)
        for i, step in enumerate(self.steps, start=1):
            if step.index != i:
                raise ValueError(
                    f"steps must be numbered 1, 2, ...; step {i} has index {step.index}"
                )
            allowed = (*self.objects, self.destination)
            if step.target is not None and step.target not in allowed:
                raise ValueError(f"step {i} targets {step.target!r}, which is not in the plan")
            for name in step.parameters:
                if name not in self.parameters:
                    raise ValueError(f"step {i} uses parameter {name!r}, which the plan lacks")
        for key, parameter in self.parameters.items():
            if key != parameter.name:
                raise ValueError(f"parameter key {key!r} differs from its name {parameter.name!r}")
        if self.version != len(self.history) + 1:
            raise ValueError(
                f"version {self.version} must be one more than the {len(self.history)} edits"
            )
        actual = self.compute_digest()
        if not self.digest:
            object.__setattr__(self, "digest", actual)
        elif self.digest != actual:
            raise ValueError("digest does not match the plan's content: the plan was altered")
        return self

    # ----------------------------------------------------------------- content
    def compute_digest(self) -> str:
        """SHA-256 hex of the current content (all fields but ``digest`` and ``metadata``)."""
        content = self.model_dump(mode="json", exclude={"digest", "metadata"})
        blob = json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()

    def is_intact(self) -> bool:
        """Whether ``digest`` still matches the content (False if it was altered in place)."""
        return self.digest == self.compute_digest()

    def value(self, name: str) -> float:
        """The value of parameter ``name``, metres."""
        if name not in self.parameters:
            names = ", ".join(self.parameters) or "none"
            raise InvalidInputError(f"The plan has no parameter {name!r}; it has: {names}.")
        return self.parameters[name].value

    def place_height(self, step: Step) -> float:
        """For a PLACE step: the held object's underside above its seat, metres.

        ``drop_height + stack_level * stack_clearance`` (``stack_clearance`` only where the
        plan has it). The seat is the destination's top face, or for a stack the top of the
        blocks already on it, which only perception measures (the Motion agent adds it).
        """
        if not isinstance(step, Step) or step.primitive is not Primitive.PLACE:
            what = step.primitive.value if isinstance(step, Step) else type(step).__name__
            raise InvalidInputError(f"place_height needs a PLACE step, not {what}.")
        for name in ("drop_height", "stack_clearance")[: 2 if step.stack_level else 1]:
            self.value(name)  # a typed error naming the missing parameter
        return place_height(self.parameters, step)

    # --------------------------------------------------------------- rendering
    def __str__(self) -> str:
        return self.to_text()

    def to_text(self) -> str:
        """A plain-text rendering for a person deciding whether to approve."""
        return _plan_text(self)

    def to_markdown(self) -> str:
        """A Markdown rendering (headings, numbered steps, a parameter table)."""
        return _plan_markdown(self)


def place_height(parameters: Mapping[str, Parameter], step: Step) -> float:
    """A PLACE step's release height from the plan's parameters, metres.

    ``drop_height + stack_level * stack_clearance``: the held object's underside above the
    destination's top face plus, in a stack, the measured heights of the blocks under it
    (which the Motion agent adds from perception). The one place this sum is written (the
    template's reason and the Motion agent both call it).
    """
    height = parameters["drop_height"].value
    if step.stack_level:
        height += step.stack_level * parameters["stack_clearance"].value
    return height


def format_length(metres: float) -> str:
    """A length for people: ``"15 cm"``, ``"1.5 cm"``, ``"3 mm"``."""
    if abs(metres) >= 0.01 or metres == 0:
        return f"{metres * 100:.3g} cm"
    return f"{metres * 1000:.3g} mm"


def format_quantity(value: float, unit: str) -> str:
    """A parameter's value for people in its unit: a length as :func:`format_length`, a
    speed (``unit="m/s"``) as ``"5 cm/s"``."""
    if unit == "m/s":
        return f"{format_length(value)}/s"
    return format_length(value)


def _describe_task(plan: Plan) -> str:
    from hammr.tasks import registry

    return registry.get(plan.task).describe(plan)


def _check_task(name: str, category: Category) -> None:
    """A plan's task must be registered and of the plan's kind (ValueError otherwise)."""
    from hammr.tasks import registry

    try:
        task = registry.get(name)
    except InvalidInputError as exc:
        raise ValueError(str(exc)) from None
    if task.category != category:
        raise ValueError(
            f"category {category.value} maps to task {registry.of_kind(category).name}, not {name}"
        )


def _interpreted_by(plan: Plan) -> str:
    source = plan.metadata.get("interpreted_by", "rules")
    return str(source)


def _awaiting(plan: Plan) -> str:
    return (
        f"AWAITING APPROVAL: nothing moves until this exact plan (version {plan.version}, "
        f"digest {plan.digest[:12]}) is approved. Approve, reject, or ask for an edit in words."
    )


def _step_head(step: Step) -> str:
    head = step.primitive.value
    if step.target is not None:
        head += f"({step.target})"
    if step.parameters:
        head += "  [" + ", ".join(step.parameters) + "]"
    if step.gripper_after is not None:
        head += f"  -> gripper {step.gripper_after}"
    return head


def _plan_text(plan: Plan) -> str:
    lines = [
        f"Plan v{plan.version}: {plan.task} ({plan.category.value})",
        f"  Command:   {plan.command!r}",
        f"  Task:      {_describe_task(plan)}",
        f"  Risk:      {plan.risk.name} - {plan.risk_reason}",
        f"  Read by:   {_interpreted_by(plan)}",
        "",
        f"Steps ({len(plan.steps)}):",
    ]
    width = len(str(len(plan.steps)))
    for step in plan.steps:
        lines.append(f"  {step.index:>{width}}. {_step_head(step)}")
        lines.append(f"  {'':>{width}}  why: {step.justification}")
    lines += ["", "Parameters (edit in words, e.g. 'set approach height to 12 cm'):"]
    for p in plan.parameters.values():
        lines.append(
            f"  {p.name:<16} {p.value:.4g} {p.unit} ({format_quantity(p.value, p.unit)})  "
            f"range {p.describe_range()}, default {p.default:g} {p.unit}"
        )
        lines.append(f"  {'':<16} {p.description}")
    lines += ["", "Edit history:"]
    if not plan.history:
        lines.append("  (none: as planned)")
    for rev in plan.history:
        lines.append(f"  v{rev.version} <- {rev.request!r} ({rev.interpreted_by})")
        lines.extend(f"       {change}" for change in rev.changes)
    lines += ["", f"Digest: {plan.digest}", f">>> {_awaiting(plan)}"]
    return "\n".join(lines)


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _plan_markdown(plan: Plan) -> str:
    lines = [
        f"## Plan v{plan.version}: `{plan.task}` ({plan.category.value})",
        "",
        f"- **Command:** {_md_cell(plan.command)}",
        f"- **Task:** {_describe_task(plan)}",
        f"- **Risk:** **{plan.risk.name}** - {plan.risk_reason}",
        f"- **Read by:** {_interpreted_by(plan)}",
        "",
        "### Steps",
        "",
    ]
    for step in plan.steps:
        lines.append(f"{step.index}. `{_step_head(step)}`  ")
        lines.append(f"   {step.justification}")
    lines += [
        "",
        "### Parameters",
        "",
        "| name | value | range | default | meaning |",
        "|---|---|---|---|---|",
    ]
    for p in plan.parameters.values():
        lines.append(
            f"| `{p.name}` | {p.value:.4g} {p.unit} | {p.min:g}-{p.max:g} {p.unit} "
            f"| {p.default:g} {p.unit} "
            f"| {_md_cell(p.description)} |"
        )
    lines += ["", "### Edit history", ""]
    if not plan.history:
        lines.append("_None: as planned._")
    for rev in plan.history:
        lines.append(f"- v{rev.version}: {_md_cell(rev.request)} ({rev.interpreted_by})")
        lines.extend(f"  - {_md_cell(change)}" for change in rev.changes)
    lines += ["", f"Digest: `{plan.digest}`", "", f"> **{_awaiting(plan)}**"]
    return "\n".join(lines)
