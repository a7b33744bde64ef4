"""A diagnostic detector: hammr's ColorDetector for the form, colour decided by hue alone.

Not a figure of hammr's: ``run.py --diagnostic-hue`` uses it to get past colour naming and
find what fails after perception (grasping, lifting, stacking) while colour naming is being
fixed. It asks hammr's own detector for each phrase's kind with no colour (the task's object
hints stripped of their colours), then keeps the regions whose mean hue (HSV, over the
region's mask) lies within ``HUE_WINDOW`` degrees of the phrase's colour's nominal hue in
hammr's vocabulary (hammr.colors.COLORS). A calibration a user would make by hand.
"""

from __future__ import annotations

import colorsys
from dataclasses import replace

import numpy as np

from hammr.backend import Observation
from hammr.colors import COLORS
from hammr.perception.color_detector import ColorDetector
from hammr.perception.detector import Detection2D, FrameContext
from hammr.perception.phrases import parse_prompt

HUE_WINDOW = 30.0
"""Largest hue difference, degrees, between a region and the phrase's nominal colour."""


def _hue(rgb: np.ndarray) -> float:
    r, g, b = (float(c) / 255.0 for c in rgb)
    return 360.0 * colorsys.rgb_to_hsv(r, g, b)[0]


class HueDetector:
    """hammr's ColorDetector with colours judged by hue against the nominal vocabulary."""

    def __init__(self) -> None:
        self.inner = ColorDetector()

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        return self.detect_in(observation, prompt, FrameContext())

    def detect_in(
        self, observation: Observation, prompt: str, context: FrameContext
    ) -> list[Detection2D]:
        bare = replace(context, objects=tuple(replace(o, color=None) for o in context.objects))
        out: list[Detection2D] = []
        for q in parse_prompt(prompt):
            if q.color is None or q.kind is None:
                out.extend(self.inner.detect_in(observation, q.phrase, context))
                continue
            want = _hue(np.array(COLORS[q.color]) * 255.0)
            for d in self.inner.detect_in(observation, str(q.kind), bare):
                if d.mask is None:
                    continue
                hue = _hue(np.median(observation.rgb[d.mask], axis=0))
                diff = abs((hue - want + 180.0) % 360.0 - 180.0)
                if diff <= HUE_WINDOW:
                    out.append(replace(d, phrase=q.phrase, color=q.color))
        return out
