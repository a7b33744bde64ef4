"""PerceptionAgent: the plan's words -> objects located in the robot base frame.

It runs open-vocabulary 3D grounding (:mod:`hammr.perception`) on the Sensing agent's
observations, fusing every camera, and never falls back on a guessed position: a named object
that cannot be found raises :class:`~hammr.errors.PerceptionError`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hammr.backend import GripperGeometry, ObjectDescription, Observation, RobotState, TaskInfo
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception import detect_object_3d, detect_objects_3d
from hammr.perception.detector import Detector
from hammr.perception.ground import Object3D
from hammr.perception.selfmask import ToolPose, robot_pixels
from hammr.plan import Category, Plan

__all__ = ["PerceptionAgent", "SceneEstimate"]

_ON_DESTINATION = 0.05
"""Horizontal distance (m) under which a block counts as already standing on the destination."""


_SURROUNDING = 0.06
"""How far beyond an object's footprint (m) its surrounding points are kept."""
_HAND_REACH = 0.11
"""Least radius (m) around an object's centre within which points are kept: the hand of a
gripper centred on the object covers about this much."""


@dataclass(frozen=True, eq=False)
class SceneEstimate:
    """Objects found for a plan: phrase -> instances, best first (robot base frame).

    ``surroundings`` holds, per instance, the measured surface points (``(N, 3)``, base frame,
    m) on and around the object above its supporting surface: what a grasp must fit between.
    """

    objects: Mapping[str, tuple[Object3D, ...]]
    surroundings: Mapping[str, tuple[NDArray[np.float32], ...]] = field(default_factory=dict)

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
            hand removed from views without a robot mask; ``None``: a generous generic hand.

    What perception knows besides the pixels is set per call: the task's nominal object
    descriptions (``task``, from ``TaskInfo.objects``: hints, never required) and the robot's
    measured state (``state``: the hand's pose, to remove it from views that carry no robot
    mask).
    """

    def __init__(
        self, detector: Detector | None = None, *, gripper: GripperGeometry | None = None
    ) -> None:
        self._detector = detector
        self._gripper = gripper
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

    def _locate(self, observations: Sequence[Observation], phrase: str) -> tuple[Object3D, ...]:
        return tuple(
            detect_objects_3d(
                observations,
                phrase,
                detector=self._detector,
                objects=self._objects,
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
        return SceneEstimate(objects, _surroundings(observations, objects, self._tool))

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
        standing on it are left out. Raises PerceptionError when no block is left to take.
        """
        if plan.category is not Category.STACK or plan.destination is None:
            raise InvalidInputError("relocate looks again only at a stack in progress.")
        self._tool = ToolPose.from_state(state, self._gripper) if state is not None else None
        base = previous.first(plan.destination)
        blocks = self._blocks_off(observations, plan.objects[0], base)
        if not blocks:
            raise PerceptionError(f"No {plan.objects[0]!r} is left off the {plan.destination}.")
        objects = {plan.objects[0]: blocks, plan.destination: (base,)}
        return SceneEstimate(objects, _surroundings(observations, objects, self._tool))

    def _blocks_off(
        self, observations: Sequence[Observation], phrase: str, base: Object3D
    ) -> tuple[Object3D, ...]:
        return tuple(
            b
            for b in self._locate(observations, phrase)
            if np.hypot(*(b.position[:2] - base.position[:2])) > _ON_DESTINATION
        )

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
        blocks = self._blocks_off(observations, phrase, base)
        if len(blocks) < plan.count:
            raise PerceptionError(
                f"The plan stacks {plan.count} x {phrase!r}, but only {len(blocks)} were found "
                f"off the {destination}; check the scene or lower the count."
            )
        objects = {phrase: blocks, destination: (base,)}
        return SceneEstimate(objects, _surroundings(observations, objects, self._tool))


def _surroundings(
    observations: Sequence[Observation],
    objects: Mapping[str, tuple[Object3D, ...]],
    tool: ToolPose | None = None,
) -> dict[str, tuple[NDArray[np.float32], ...]]:
    """Per instance, the points within its footprint + a margin, above its underside (the
    robot's own points left out: a grasp need not fit around the hand that makes it)."""
    cloud = np.concatenate(
        [o.points[~robot_pixels(o, tool, grow=1)].reshape(-1, 3) for o in observations]
    )
    every = [obj for instances in objects.values() for obj in instances]
    lowest = min(float(o.top_z - o.size[2]) for o in every) + 0.004
    highest = max(float(o.top_z) for o in every) + 0.15
    with np.errstate(invalid="ignore"):  # NaN where a camera saw nothing
        cloud = cloud[(cloud[:, 2] > lowest) & (cloud[:, 2] < highest)]  # drops the table once
    kept: dict[str, tuple[NDArray[np.float32], ...]] = {}
    for phrase, instances in objects.items():
        around = []
        for obj in instances:
            footprint = float(np.hypot(obj.size[0], obj.size[1])) / 2.0
            radius = max(footprint + _SURROUNDING, _HAND_REACH)
            bottom = float(obj.top_z - obj.size[2])
            near = (
                (np.hypot(*(cloud[:, :2] - obj.position[:2]).T) < radius)
                & (cloud[:, 2] > bottom + 0.004)
                & (cloud[:, 2] < obj.top_z + 0.15)
            )
            around.append(cloud[near])
        kept[phrase] = tuple(around)
    return kept
