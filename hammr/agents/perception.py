"""PerceptionAgent: the plan's words -> objects located in the robot base frame.

It runs open-vocabulary 3D grounding (:mod:`hammr.perception`) on the Sensing agent's
observations, fusing every camera, and never falls back on a guessed position: a named object
that cannot be found raises :class:`~hammr.errors.PerceptionError`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import NDArray

from hammr.agents.still_there import object_pixels_moved
from hammr.backend import (
    Capabilities,
    GripperGeometry,
    ObjectDescription,
    Observation,
    RobotState,
    TaskInfo,
)
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception import detect_object_3d, detect_objects_3d
from hammr.perception.color_detector import hint_for
from hammr.perception.colors import normalize_color_word
from hammr.perception.detector import Detector
from hammr.perception.ground import Object3D
from hammr.perception.phrases import parse_phrase
from hammr.perception.selfmask import ToolPose, robot_pixels
from hammr.plan import Category, Plan

__all__ = [
    "PerceptionAgent",
    "SceneEstimate",
    "expected_in_view",
    "finger_reach",
    "hand_reach",
    "over_footprint",
    "unmoved",
]

_GENERIC_HAND: GripperGeometry = next(
    f.default
    for f in fields(ToolPose)
    if f.name == "gripper" and isinstance(f.default, GripperGeometry)
)
"""The hand the self-filter assumes when a backend declares none (:class:`ToolPose`'s)."""


def over_footprint(obj: Object3D, base: Object3D) -> bool:
    """Whether ``obj``'s centre lies in the column above ``base``'s measured footprint.

    The footprint is ``base``'s rectangle of sides ``size[:2]`` turned by its ``yaw`` (a disc
    of the larger side for a round ``base``), base frame. A block standing on ``base`` has its
    centre there; one beside it is off by at least its own half width.
    """
    d = np.asarray(obj.position[:2], dtype=float) - np.asarray(base.position[:2], dtype=float)
    half = np.asarray(base.size[:2], dtype=float) / 2.0
    if base.yaw is None:
        return bool(np.hypot(*d) <= float(half.max()))
    c, s = np.cos(base.yaw), np.sin(base.yaw)
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    return bool(np.all(np.abs(local) <= half))


def expected_in_view(
    objects: tuple[ObjectDescription, ...], phrase: str, placed: int
) -> tuple[ObjectDescription, ...]:
    """The task's object descriptions as a look at a stack in progress should count them.

    ``placed`` blocks of ``phrase`` stand on one another on the destination by now, and a
    camera sees them as one column, not as ``placed`` objects of their colour. The
    description that ``phrase`` names (its kind and colour) counts ``placed - 1`` fewer (at
    least one); every other description, and every description when ``phrase`` names no
    colour, is kept as it is.

    The colour detector fits each frame's light so that as many objects look like a known
    colour as the task says it holds (:func:`hammr.perception.colors.plausible_lightings`)
    and names others after that colour while too few do (``match_color``): counting stacked
    blocks one by one, it bends the light or the names until blocks of a near colour (gray
    ones for silver, white ones for gray) make up the number.
    """
    if placed <= 1:
        return objects
    try:
        query = parse_phrase(phrase)
    except InvalidInputError:
        return objects
    hint = hint_for(query, objects)
    if query.color is None or hint is None or not hint.color:
        return objects
    if normalize_color_word(hint.color) != query.color:
        return objects
    fewer = replace(hint, count=max(1, hint.count - placed + 1))
    return tuple(fewer if d is hint else d for d in objects)


_SAME_BLOCK = 0.02
"""m: a block found within this distance (horizontally) of an earlier estimate is that block."""

_UNMOVED_PIXELS = 30
"""Pixels of a block one camera must see again at their earlier depth to show it still there."""

_MOVED_SHARE = 0.05
"""Of a block's pixels seen again (at their depth or farther), the most that may now see
farther in any camera for it to count as not moved."""


def _apart(a: Object3D, b: Object3D) -> bool:
    d = np.asarray(a.position[:2], dtype=float) - np.asarray(b.position[:2], dtype=float)
    return float(np.hypot(*d)) > _SAME_BLOCK


def unmoved(obj: Object3D, before: Sequence[Observation], after: Sequence[Observation]) -> bool:
    """Whether the cameras show that ``obj``, located from the frames ``before``, still
    stands where it was in the frames ``after``.

    Each camera that kept its pose compares the pixels that saw the object's upper part then
    (:func:`hammr.agents.still_there.object_pixels_moved`): in every such camera at most
    :data:`_MOVED_SHARE` of those seen again may now see farther (the object gone from
    them), and at least one camera must see :data:`_UNMOVED_PIXELS` of them at their
    earlier depth. Pixels now hidden (the arm, a stack in front) count neither way; a camera
    that moved (the wrist's) is not compared. A block nudged by a few millimetres uncovers
    what lay behind its edge and fails.
    """
    now = {o.camera: o for o in after}
    confirmed = False
    for earlier in before:
        later = now.get(earlier.camera)
        if later is None:
            continue
        seen = object_pixels_moved(earlier, later, obj)
        if seen is None or seen.pixels == 0:
            continue
        if seen.moved > _MOVED_SHARE * max(seen.same + seen.moved, 1):
            return False
        confirmed |= seen.same >= _UNMOVED_PIXELS
    return confirmed


def hand_reach(gripper: GripperGeometry, capabilities: Capabilities | None = None) -> float:
    """How far (m, horizontally) from the tool centre point the hand reaches: the half
    diagonal of the hand, leaning out by its clearance above the tool centre point at the
    largest tilt the robot takes (straight down when ``capabilities`` are not known)."""
    tilt = capabilities.max_tilt if capabilities is not None else 0.0
    lean = gripper.hand_clearance * float(np.sin(min(max(tilt, 0.0), np.pi / 2)))
    return float(np.hypot(gripper.hand_half_length, gripper.hand_half_width)) + lean


def finger_reach(gripper: GripperGeometry) -> float:
    """How far (m) fully open fingers come down beyond the edge of an object they close on."""
    return gripper.max_opening / 2.0 + gripper.finger_depth


@dataclass(frozen=True, eq=False)
class SceneEstimate:
    """Objects found for a plan: phrase -> instances, best first (robot base frame).

    ``surroundings`` holds, per instance, the measured surface points (``(N, 3)``, base frame,
    m) on and around the object above its supporting surface: what a grasp must fit between.
    ``stack_top`` (stack plans) is the measured top (z, m) of the blocks of the plan's phrase
    found standing on the destination, ``None`` when none stands there. ``placed`` (stack
    plans) is how many blocks the plan has put on the destination when the estimate is looked
    at again (the Motion agent's count; 0 before the first is put there). ``frames`` are the
    observations it was located from (a later look tells by them what has not moved).
    """

    objects: Mapping[str, tuple[Object3D, ...]]
    surroundings: Mapping[str, tuple[NDArray[np.float32], ...]] = field(default_factory=dict)
    stack_top: float | None = None
    placed: int = 0
    frames: tuple[Observation, ...] = ()

    def points_around(self, phrase: str, index: int = 0) -> NDArray[np.float32]:
        """Surface points around instance ``index`` of ``phrase`` (empty if none were kept)."""
        kept = self.surroundings.get(phrase, ())
        return kept[index] if index < len(kept) else np.empty((0, 3), np.float32)

    def first(self, phrase: str) -> Object3D:
        """The best instance of ``phrase``."""
        return self.instances(phrase)[0]

    def instances(self, phrase: str) -> tuple[Object3D, ...]:
        """Every instance of ``phrase`` found, best first."""
        found = self.objects.get(phrase)
        if not found:
            known = ", ".join(repr(p) for p in self.objects)
            raise PerceptionError(f"No object was located for {phrase!r}; located: {known}.")
        return found

    def summary(self) -> dict[str, list[dict[str, object]]]:
        """Plain data for logs: phrase -> positions (m), yaws (rad), confidences, and where each
        position came from (``source``: ``"depth"``, or from colour alone, less certain)."""
        return {
            phrase: [
                {
                    "position": [round(float(v), 4) for v in o.position],
                    "top_z": round(float(o.top_z), 4),
                    "yaw": None if o.yaw is None else round(float(o.yaw), 4),
                    "size": [round(float(v), 4) for v in o.size],
                    "confidence": round(float(o.confidence), 3),
                    "color": o.color,
                    "cameras": list(o.cameras),
                    "source": o.source,
                }
                for o in found
            ]
            for phrase, found in self.objects.items()
        }


class PerceptionAgent:
    """Locates a plan's objects and destination in observations.

    Args:
        detector: the 2D detector; ``None`` uses the embedded colour-and-depth detector.
        gripper: the robot's gripper geometry (``RobotBackend.gripper``), which shapes the
            hand removed from views without a robot mask and how far around an object its
            surroundings are kept; ``None``: a generous generic hand.
        capabilities: the robot's capabilities (``RobotBackend.capabilities``): a hand that
            tilts reaches further sideways; ``None``: straight down only.

    What perception knows besides the pixels is set per call: the task's nominal object
    descriptions (``task``, from ``TaskInfo.objects``: hints, never required) and the robot's
    measured state (``state``: the hand's pose, to remove it from views that carry no robot
    mask).
    """

    def __init__(
        self,
        detector: Detector | None = None,
        *,
        gripper: GripperGeometry | None = None,
        capabilities: Capabilities | None = None,
    ) -> None:
        self._detector = detector
        self._gripper = gripper
        hand = gripper if gripper is not None else _GENERIC_HAND
        self._hand_reach = hand_reach(hand, capabilities)
        self._finger_reach = finger_reach(hand)
        self._objects: tuple[ObjectDescription, ...] = ()
        self._tool: ToolPose | None = None

    def _set_context(self, task: TaskInfo | None, state: RobotState | None) -> None:
        if task is not None:
            self._objects = tuple(task.objects)
        self._tool = ToolPose.from_state(state, self._gripper) if state is not None else None

    def locate(
        self,
        observations: Sequence[Observation],
        phrase: str,
        *,
        task: TaskInfo | None = None,
        state: RobotState | None = None,
    ) -> tuple[Object3D, ...]:
        """Every instance of one phrase, best first; PerceptionError when there is none."""
        self._set_context(task, state)
        return self._locate(observations, phrase)

    def _locate(
        self,
        observations: Sequence[Observation],
        phrase: str,
        objects: tuple[ObjectDescription, ...] | None = None,
    ) -> tuple[Object3D, ...]:
        return tuple(
            detect_objects_3d(
                observations,
                phrase,
                detector=self._detector,
                objects=self._objects if objects is None else objects,
                tool=self._tool,
            )
        )

    def perceive(
        self,
        observations: Sequence[Observation],
        plan: Plan,
        *,
        task: TaskInfo | None = None,
        state: RobotState | None = None,
    ) -> SceneEstimate:
        """Locate every object and the destination the plan's steps name.

        ``task`` (its ``objects``) and ``state`` are optional hints, see the class docs.
        For a stack of ``count`` blocks, every instance of the block phrase is located and
        those already standing on the destination are left out; fewer than ``count`` raises
        PerceptionError.
        """
        if not observations:
            raise InvalidInputError("perceive needs at least one observation.")
        self._set_context(task, state)
        if plan.category is Category.STACK:
            return self._perceive_stack(observations, plan)
        if plan.category is Category.PUSH and plan.color is None:
            self._only_button(observations, plan.objects[0])
        phrases = [*plan.objects, *([plan.destination] if plan.destination else [])]
        found = detect_object_3d(
            observations,
            " . ".join(phrases),
            detector=self._detector,
            objects=self._objects,
            tool=self._tool,
        )
        objects = {phrase: (obj,) for phrase, obj in zip(phrases, found.objects, strict=True)}
        surroundings = self._surroundings(observations, objects)
        return SceneEstimate(objects, surroundings, frames=tuple(observations))

    def _only_button(self, observations: Sequence[Observation], phrase: str) -> None:
        """A button named by no colour of its own (a light's colour says which light, not which
        button) must be the only one in the scene; PerceptionError otherwise."""
        found = self.locate(observations, phrase)
        if len(found) > 1:
            raise PerceptionError(
                f"The plan presses {phrase!r} without naming its colour, and the scene holds "
                f"{len(found)} buttons: it is ambiguous which one (a light's colour does not say "
                "which button switches it). Name the button's colour."
            )

    def relocate(
        self,
        observations: Sequence[Observation],
        plan: Plan,
        previous: SceneEstimate,
        *,
        state: RobotState | None = None,
    ) -> SceneEstimate:
        """Look again at a stack in progress: the blocks still to be stacked, best first.

        The destination keeps its earlier estimate (the growing stack now hides it); blocks
        standing on it are left out. ``previous.placed`` blocks stand on it by now: the task's
        description of the block phrase is told to expect that many fewer objects of its
        colour in view, the stack counting as one (:func:`expected_in_view`). A block of the
        earlier estimate that the cameras which saw it then show has not moved
        (:func:`unmoved`) keeps that estimate, first, in place of what this look finds there:
        the arm or the stack may hide enough of it now that it is found off its centre, or
        not at all. Raises PerceptionError when no block is left to take.
        """
        if plan.category is not Category.STACK or plan.destination is None:
            raise InvalidInputError("relocate looks again only at a stack in progress.")
        self._tool = ToolPose.from_state(state, self._gripper) if state is not None else None
        base = previous.first(plan.destination)
        phrase = plan.objects[0]
        hints = expected_in_view(self._objects, phrase, previous.placed)
        found, top = self._blocks_off(observations, phrase, base, hints)
        kept = tuple(
            b
            for b in previous.objects.get(phrase, ())
            if not over_footprint(b, base) and unmoved(b, previous.frames, observations)
        )
        blocks = (*kept, *(o for o in found if all(_apart(o, b) for b in kept)))
        if not blocks:
            raise PerceptionError(f"No {phrase!r} is left off the {plan.destination}.")
        objects = {phrase: blocks, plan.destination: (base,)}
        surroundings = self._surroundings(observations, objects)
        return SceneEstimate(
            objects, surroundings, top, placed=previous.placed, frames=tuple(observations)
        )

    def _blocks_off(
        self,
        observations: Sequence[Observation],
        phrase: str,
        base: Object3D,
        objects: tuple[ObjectDescription, ...] | None = None,
    ) -> tuple[tuple[Object3D, ...], float | None]:
        """The blocks of ``phrase`` not on ``base``, and the measured top (z, m) of those
        standing on it (``None`` when none does); ``objects``: the task's descriptions to
        use (the agent's own when ``None``)."""
        found = self._locate(observations, phrase, objects)
        on = [float(b.top_z) for b in found if over_footprint(b, base)]
        return tuple(b for b in found if not over_footprint(b, base)), max(on, default=None)

    def _perceive_stack(self, observations: Sequence[Observation], plan: Plan) -> SceneEstimate:
        if plan.destination is None or len(plan.objects) != 1:
            raise InvalidInputError("A stack plan names one block phrase and a destination.")
        phrase, destination = plan.objects[0], plan.destination
        base = detect_object_3d(
            observations,
            destination,
            detector=self._detector,
            objects=self._objects,
            tool=self._tool,
        ).objects[0]
        blocks, top = self._blocks_off(observations, phrase, base)
        if len(blocks) < plan.count:
            raise PerceptionError(
                f"The plan stacks {plan.count} x {phrase!r}, but only {len(blocks)} were found "
                f"off the {destination}; check the scene or lower the count."
            )
        objects = {phrase: blocks, destination: (base,)}
        surroundings = self._surroundings(observations, objects)
        return SceneEstimate(objects, surroundings, top, frames=tuple(observations))

    def _surroundings(
        self, observations: Sequence[Observation], objects: Mapping[str, tuple[Object3D, ...]]
    ) -> dict[str, tuple[NDArray[np.float32], ...]]:
        """Per instance, the points a hand working it may meet (the robot's own left out: a
        grasp need not fit around the hand that makes it): within the hand's reach of its
        centre, or its footprint plus the open fingers' reach where that is wider, above its
        underside."""
        return _surroundings(
            observations, objects, self._tool, self._hand_reach, self._finger_reach
        )


def _surroundings(
    observations: Sequence[Observation],
    objects: Mapping[str, tuple[Object3D, ...]],
    tool: ToolPose | None,
    reach: float,
    beyond: float,
) -> dict[str, tuple[NDArray[np.float32], ...]]:
    """Per instance, the points within ``max(footprint half diagonal + beyond, reach)`` (m,
    horizontally) of its centre, above its underside."""
    every = [obj for instances in objects.values() for obj in instances]
    lowest = min(float(o.top_z - o.size[2]) for o in every) + 0.004
    highest = max(float(o.top_z) for o in every) + 0.15
    parts = []
    for o in observations:  # one selection per camera: the height band, then not the robot
        z = o.points[..., 2]
        with np.errstate(invalid="ignore"):  # NaN where a camera saw nothing
            keep = (z > lowest) & (z < highest)  # drops the table once
        keep &= ~robot_pixels(o, tool, grow=1)
        parts.append(o.points[keep].reshape(-1, 3))
    cloud = np.concatenate(parts)
    kept: dict[str, tuple[NDArray[np.float32], ...]] = {}
    for phrase, instances in objects.items():
        around = []
        for obj in instances:
            footprint = float(np.hypot(obj.size[0], obj.size[1])) / 2.0
            radius = max(footprint + beyond, reach)
            bottom = float(obj.top_z - obj.size[2])
            near = (
                (np.hypot(*(cloud[:, :2] - obj.position[:2]).T) < radius)
                & (cloud[:, 2] > bottom + 0.004)
                & (cloud[:, 2] < obj.top_z + 0.15)
            )
            around.append(cloud[near])
        kept[phrase] = tuple(around)
    return kept
