"""PerceptionAgent: the plan's words -> objects located in the robot base frame.

It runs open-vocabulary 3D grounding (:mod:`hammr.perception`) on the Sensing agent's
observations, fusing every camera, and never falls back on a guessed position: a named object
that cannot be found raises :class:`~hammr.errors.PerceptionError`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hammr.backend import Observation
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception import detect_object_3d, detect_objects_3d
from hammr.perception.detector import Detector
from hammr.perception.ground import Object3D
from hammr.plan import Category, Plan

__all__ = ["PerceptionAgent", "SceneEstimate"]

_ON_DESTINATION = 0.05
"""Horizontal distance (m) under which a block counts as already standing on the destination."""


@dataclass(frozen=True, eq=False)
class SceneEstimate:
    """Objects found for a plan: phrase -> instances, best first (robot base frame)."""

    objects: Mapping[str, tuple[Object3D, ...]]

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
        """Plain data for logs: phrase -> positions (m), yaws (rad), confidences."""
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
                }
                for o in found
            ]
            for phrase, found in self.objects.items()
        }


class PerceptionAgent:
    """Locates a plan's objects and destination in observations.

    Args:
        detector: the 2D detector; ``None`` uses the embedded colour-and-depth detector.
    """

    def __init__(self, detector: Detector | None = None) -> None:
        self._detector = detector

    def locate(self, observations: Sequence[Observation], phrase: str) -> tuple[Object3D, ...]:
        """Every instance of one phrase, best first; PerceptionError when there is none."""
        return tuple(detect_objects_3d(observations, phrase, detector=self._detector))

    def perceive(self, observations: Sequence[Observation], plan: Plan) -> SceneEstimate:
        """Locate every object and the destination the plan's steps name.

        For a stack of ``count`` blocks, every instance of the block phrase is located and
        those already standing on the destination are left out; fewer than ``count`` raises
        PerceptionError.
        """
        if not observations:
            raise InvalidInputError("perceive needs at least one observation.")
        if plan.category is Category.STACK:
            return self._perceive_stack(observations, plan)
        phrases = [*plan.objects, *([plan.destination] if plan.destination else [])]
        found = detect_object_3d(observations, " . ".join(phrases), detector=self._detector)
        return SceneEstimate(
            {phrase: (obj,) for phrase, obj in zip(phrases, found.objects, strict=True)}
        )

    def _perceive_stack(self, observations: Sequence[Observation], plan: Plan) -> SceneEstimate:
        if plan.destination is None or len(plan.objects) != 1:
            raise InvalidInputError("A stack plan names one block phrase and a destination.")
        phrase, destination = plan.objects[0], plan.destination
        base = detect_object_3d(observations, destination, detector=self._detector).objects[0]
        blocks = [
            b
            for b in self.locate(observations, phrase)
            if np.hypot(*(b.position[:2] - base.position[:2])) > _ON_DESTINATION
        ]
        if len(blocks) < plan.count:
            raise PerceptionError(
                f"The plan stacks {plan.count} x {phrase!r}, but only {len(blocks)} were found "
                f"off the {destination}; check the scene or lower the count."
            )
        return SceneEstimate({phrase: tuple(blocks), destination: (base,)})
