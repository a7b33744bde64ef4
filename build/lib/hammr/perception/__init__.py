"""Perception: open-vocabulary 3D grounding of objects in the robot base frame.

``detect_object_3d(observations, "red cube . red sphere")`` turns camera frames and words into
object positions, yaws and sizes. The embedded default detector (:class:`ColorDetector`) needs
no weights; :class:`GroundingDinoDetector` (extra ``hammr[vision]``) plugs in through the same
:class:`Detector` protocol. torch and transformers load only when that detector is used.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "Detection2D": "hammr.perception.detector",
    "Detector": "hammr.perception.detector",
    "ColorDetector": "hammr.perception.color_detector",
    "GroundingDinoDetector": "hammr.perception.grounding_dino",
    "build_tiny_grounding_dino": "hammr.perception.grounding_dino",
    "Detection3D": "hammr.perception.ground",
    "Object3D": "hammr.perception.ground",
    "detect_object_3d": "hammr.perception.ground",
    "detect_objects_3d": "hammr.perception.ground",
    "non_max_suppression": "hammr.perception.ground",
    "Query": "hammr.perception.phrases",
    "parse_phrase": "hammr.perception.phrases",
    "parse_prompt": "hammr.perception.phrases",
    "Lighting": "hammr.perception.colors",
    "estimate_lighting": "hammr.perception.colors",
    "FrameContext": "hammr.perception.detector",
    "SupportPlane": "hammr.perception.plane",
    "Workspace": "hammr.perception.plane",
    "fit_support_plane": "hammr.perception.plane",
    "ToolPose": "hammr.perception.selfmask",
    "robot_pixels": "hammr.perception.selfmask",
    "name_color": "hammr.perception.colors",
    "match_color": "hammr.perception.colors",
    "srgb_to_lab": "hammr.perception.colors",
    "project_points": "hammr.perception.geometry",
    "backproject": "hammr.perception.geometry",
    "transform_points": "hammr.perception.geometry",
    "invert_transform": "hammr.perception.geometry",
    "points_base_from_depth": "hammr.perception.geometry",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hammr.perception' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
