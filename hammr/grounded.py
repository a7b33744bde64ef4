"""The grounded plan: what the arm will do, on which located object, where, how fast.

A :class:`~hammr.plan.Plan` speaks of phrases ("red cube"). Once the scene has been sensed and
perceived (neither moves the arm), every step can be bound to a located object and a tool goal:
that is a :class:`GroundedPlan`. It is what a person approves in the grounded order, what the
approval seals beside the plan, and what the Motion agent holds the scene to before and during
motion: each commanded tool position must lie within :attr:`GroundedPlan.tolerance` of the goal
shown, and each object within that tolerance of where it was shown and within
:data:`DEFAULT_YAW_TOLERANCE` of the yaw shown (modulo its symmetry), or nothing moves.

The MCP server, the console and the videos reuse this one type. It is a frozen pydantic model
with a JSON round trip (``model_dump_json`` / ``model_validate_json``; the image travels as
base64). Frames and units: robot base frame (x forward, y left, z up), metres, radians,
metres per second.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from hammr.plan import Primitive, format_length

__all__ = [
    "DEFAULT_TOLERANCE",
    "DEFAULT_YAW_TOLERANCE",
    "DetectionImage",
    "GroundedObject",
    "GroundedPlan",
    "GroundedStep",
    "Vec3",
]

DEFAULT_TOLERANCE = 0.02
"""How far (m) the scene and each commanded tool position may drift from the grounded plan
shown before the Motion agent refuses to move: about a fifth of the smallest object hammr
expects to grasp, and four times a move's usual settling error."""

DEFAULT_YAW_TOLERANCE = math.radians(10.0)
"""How far (rad) each object the plan acts on may have turned about +z from the yaw shown
(modulo its symmetry: a cube's faces repeat every quarter turn, an oblong footprint's every half
turn; :mod:`hammr.perception.symmetry`) before the Motion agent refuses to move: the grasp yaw
approved was chosen for the faces shown, and 10 degrees off them leaves a 5 cm cube 5.8 cm
across the fingers (``s * (cos + sin)``) where the faces gave 5 cm, within what a two-finger
grasp closes on squarely; a perceived yaw varies by about 3 degrees from look to look."""


def _finite3(value: tuple[float, float, float]) -> tuple[float, float, float]:
    if not all(math.isfinite(v) for v in value):
        raise ValueError(f"a position must be three finite numbers, got {value}")
    return value


Vec3 = Annotated[tuple[float, float, float], AfterValidator(_finite3)]
"""Three finite numbers: a position or extents in the robot base frame, metres."""

_MODEL = ConfigDict(frozen=True, extra="forbid")

_FROM_COLOUR = {
    "rgb-triangulated": ", position from colour alone (no depth; rays of several cameras): "
    "less certain",
    "rgb-size": ", position from colour alone (no depth; one camera and the nominal size): "
    "less certain",
}
"""What the approval text adds for a position not measured in depth."""
_HEX64 = r"^[0-9a-f]{64}$"


class GroundedObject(BaseModel):
    """One located object a step acts on (robot base frame).

    Attributes:
        key: unique name in this grounded plan, ``"<phrase>#<instance + 1>"``.
        phrase: the plan's phrase it answers (``"red cube"``).
        instance: which instance of the phrase, 0 = best; a stack's k-th cycle takes the k-th.
        position: centre of its bounding box, m.
        top_z: height of its top face, m.
        size: extents along its own x, y, z, m.
        yaw: footprint rotation about +z from +x, rad; ``None`` for round objects.
        confidence: perception's confidence in [0, 1].
        cameras: the cameras it was seen in.
        source: where its position came from: ``"depth"`` (its own measured points), or from
            colour alone for a marker absent from depth, ``"rgb-triangulated"`` (its outline
            seen by two or more cameras) or ``"rgb-size"`` (one camera and its nominal size):
            less certain, good for a goal to reach, never grasped at.
    """

    model_config = _MODEL

    key: str = Field(min_length=1, max_length=120)
    phrase: str = Field(min_length=1, max_length=100)
    instance: int = Field(ge=0)
    position: Vec3
    top_z: float = Field(allow_inf_nan=False)
    size: Vec3
    yaw: float | None = Field(default=None, allow_inf_nan=False)
    confidence: float = Field(ge=0.0, le=1.0)
    cameras: tuple[str, ...] = ()
    source: Literal["depth", "rgb-triangulated", "rgb-size"] = "depth"


class GroundedStep(BaseModel):
    """One plan step bound to the scene.

    Attributes:
        index: the plan step's 1-based index.
        primitive: the plan step's primitive.
        object: key of the :class:`GroundedObject` it acts on, or ``None``.
        gripper: ``"open"`` / ``"close"`` for a gripper step, else ``None``.
        tool_goal: the tool-centre position at the end of the step, m (``None`` for gripper
            steps).
        relative: the goal is an offset from the tool's measured position when the step
            starts (LIFT, RETRACT); ``tool_goal`` is where that offset lands from the goal
            before it, and the executed goal must stay within the tolerance of it.
        yaw: the tool yaw commanded, rad; ``None`` keeps the current yaw.
        speed: the tool speed commanded, m/s (``None`` for gripper steps).
        approach: the tool's approach direction commanded (unit vector, base frame), or
            ``None`` for straight down.
        approach_reason: why the tool comes at the object that way (approach steps).
        stack_top: a stack's TRANSPORT_TO and PLACE steps: z (m) of the top of the stack the
            block goes onto, from measurement: the destination's top face (or the blocks seen
            standing on it) plus the measured heights of ``stack_below``; ``None`` elsewhere.
        stack_below: keys of the blocks this plan has put on the stack before this step,
            first first (their measured heights are in ``objects``).
    """

    model_config = _MODEL

    index: int = Field(ge=1)
    primitive: Primitive
    object: str | None = None
    gripper: Literal["open", "close"] | None = None
    tool_goal: Vec3 | None = None
    relative: bool = False
    yaw: float | None = Field(default=None, allow_inf_nan=False)
    speed: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)
    approach: Vec3 | None = None
    approach_reason: str | None = None
    stack_top: float | None = Field(default=None, allow_inf_nan=False)
    stack_below: tuple[str, ...] = ()

    @model_validator(mode="after")
    def _check(self) -> GroundedStep:
        is_gripper = self.primitive in (Primitive.OPEN_GRIPPER, Primitive.CLOSE_GRIPPER)
        if is_gripper != (self.gripper is not None):
            raise ValueError(f"step {self.index}: only gripper steps name a gripper action")
        if is_gripper and (self.tool_goal is not None or self.speed is not None):
            raise ValueError(f"step {self.index}: a gripper step has no tool goal or speed")
        if not is_gripper and (self.tool_goal is None or self.speed is None):
            raise ValueError(f"step {self.index}: a motion step needs its tool goal and speed")
        return self


class DetectionImage(BaseModel):
    """A camera image with the located objects drawn on it (PNG, base64 in JSON).

    Attributes:
        camera: the camera it came from.
        png: the PNG bytes.
        sha256: SHA-256 hex of ``png`` (the grounded plan's digest covers it through this).
    """

    model_config = ConfigDict(
        frozen=True, extra="forbid", ser_json_bytes="base64", val_json_bytes="base64"
    )

    camera: str = Field(min_length=1)
    png: bytes = Field(min_length=8, repr=False)
    sha256: str = Field(default="", pattern=r"^([0-9a-f]{64})?$")

    @model_validator(mode="after")
    def _check(self) -> DetectionImage:
        actual = hashlib.sha256(self.png).hexdigest()
        if not self.png.startswith(b"\x89PNG\r\n\x1a\n"):
            raise ValueError("the image must be a PNG")
        if not self.sha256:
            object.__setattr__(self, "sha256", actual)
        elif self.sha256 != actual:
            raise ValueError("the image does not match its sha256")
        return self


class GroundedPlan(BaseModel):
    """A plan bound to the perceived scene: the thing a person approves in the grounded order.

    Attributes:
        plan_digest: digest of the :class:`~hammr.plan.Plan` it grounds.
        task: the plan's task name.
        objects: the located objects the steps act on.
        steps: one entry per plan step, in order.
        tolerance: how far (m) any object may have moved, and any commanded tool position may
            lie, from what is shown here before the Motion agent refuses to move.
        start_tool_position: the tool's measured position when the plan was grounded, m.
        image: a camera image with the objects drawn on it, or ``None``.
        digest: SHA-256 hex of every field but ``digest`` (the image by its ``sha256``);
            computed on construction, and a given digest that does not match fails validation.
    """

    model_config = _MODEL

    plan_digest: str = Field(pattern=_HEX64)
    task: str = Field(min_length=1)
    objects: tuple[GroundedObject, ...]
    steps: tuple[GroundedStep, ...] = Field(min_length=1)
    tolerance: float = Field(gt=0.0, le=0.1, allow_inf_nan=False)
    start_tool_position: Vec3
    image: DetectionImage | None = None
    digest: str = Field(default="", pattern=r"^([0-9a-f]{64})?$")

    @model_validator(mode="after")
    def _check(self) -> GroundedPlan:
        keys = [o.key for o in self.objects]
        if len(set(keys)) != len(keys):
            raise ValueError("object keys must be unique")
        for i, step in enumerate(self.steps, start=1):
            if step.index != i:
                raise ValueError(f"steps must be numbered 1, 2, ...; step {i} has {step.index}")
            if step.object is not None and step.object not in keys:
                raise ValueError(f"step {i} acts on {step.object!r}, which is not located")
            unknown = [k for k in step.stack_below if k not in keys]
            if unknown:
                raise ValueError(f"step {i} stacks onto {unknown[0]!r}, which is not located")
        actual = self.compute_digest()
        if not self.digest:
            object.__setattr__(self, "digest", actual)
        elif self.digest != actual:
            raise ValueError("digest does not match the grounded plan's content")
        return self

    def compute_digest(self) -> str:
        """SHA-256 hex of the current content (all but ``digest``; the image by its hash)."""
        content = self.model_dump(mode="json", exclude={"digest", "image"})
        content["image"] = None if self.image is None else self.image.sha256
        for step in content["steps"]:  # fields added later: absent, a digest stays as it was
            if step["stack_top"] is None and not step["stack_below"]:
                del step["stack_top"], step["stack_below"]
        blob = json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()

    def is_intact(self) -> bool:
        """Whether ``digest`` still matches the content."""
        return self.digest == self.compute_digest()

    def object(self, key: str) -> GroundedObject:
        """The located object named ``key`` (KeyError if there is none)."""
        for obj in self.objects:
            if obj.key == key:
                return obj
        raise KeyError(key)

    def to_text(self) -> str:
        """What the arm will do, step by step, for a person deciding whether to approve."""
        lines = [
            f"Grounded in the scene (robot base frame, metres; digest {self.digest[:12]}):",
            "  Objects:",
        ]
        for o in self.objects:
            yaw = "round" if o.yaw is None else f"yaw {math.degrees(o.yaw):.0f} deg"
            lines.append(
                f"    {o.key:<18} at {_xyz(o.position)}, top {o.top_z:.3f}, size "
                f"{_xyz(o.size)}, {yaw}, confidence {o.confidence:.2f}"
                + ("" if o.source == "depth" else _FROM_COLOUR[o.source])
            )
        lines.append("  Steps:")
        for s in self.steps:
            if s.gripper is not None:
                lines.append(f"    {s.index:>2}. {s.primitive.value}: gripper {s.gripper}")
                continue
            assert s.tool_goal is not None and s.speed is not None
            on = f" on {s.object}" if s.object else ""
            rel = " (from the measured tool position)" if s.relative else ""
            yaw = "" if s.yaw is None else f", tool yaw {math.degrees(s.yaw):.0f} deg"
            lines.append(
                f"    {s.index:>2}. {s.primitive.value}{on}: tool to {_xyz(s.tool_goal)}{rel} "
                f"at {s.speed:.2f} m/s{yaw}"
            )
            if s.stack_top is not None:
                below = "".join(
                    f" + {k} ({format_length(self.object(k).size[2])})" for k in s.stack_below
                )
                lines.append(
                    f"        onto the stack top at z {s.stack_top:.3f}: the top of {s.object}"
                    f"{below}, as measured"
                )
        lines.append(
            f"  Tolerance: {format_length(self.tolerance)}: if any object has moved, or any "
            "goal would lie, farther than this from what is shown, or any object has turned by "
            f"more than {math.degrees(DEFAULT_YAW_TOLERANCE):.0f} deg from its yaw shown "
            "(modulo its symmetry), the arm does not move."
        )
        return "\n".join(lines)  # the image is announced by whoever shows or writes it


def _xyz(v: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in v) + ")"
