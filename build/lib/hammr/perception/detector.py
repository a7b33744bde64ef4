"""The Detector protocol: an image and a prompt in, 2D detections out.

Pixels are ``(u, v)`` = (column, row); boxes are ``(x0, y0, x1, y1)`` in pixels with ``x1``,
``y1`` exclusive, clipped to the image.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from hammr.backend import ObjectDescription, Observation
from hammr.errors import InvalidInputError

if TYPE_CHECKING:
    from hammr.perception.plane import SupportPlane

__all__ = ["ContextDetector", "Detection2D", "Detector", "FrameContext"]


@dataclass(frozen=True, eq=False)
class Detection2D:
    """One object found in one image.

    Attributes:
        phrase: the prompt phrase it answers, as normalised by
            :func:`hammr.perception.phrases.parse_phrase` (e.g. ``"red cube"``).
        box: ``(x0, y0, x1, y1)`` pixel box, clipped to the image, ``x0 < x1``, ``y0 < y1``.
        score: detector confidence in [0, 1].
        mask: ``(H, W)`` bool mask of the object's pixels, or ``None`` if the detector gives
            only a box.
        color: colour or look the detector measured, or ``None``.
        kind: object kind the detector measured (``"cube"``, ``"sphere"``, ...), or ``None``.
    """

    phrase: str
    box: tuple[int, int, int, int]
    score: float
    mask: NDArray[np.bool_] | None = None
    color: str | None = None
    kind: str | None = None

    def __post_init__(self) -> None:
        x0, y0, x1, y1 = self.box
        if not (x0 < x1 and y0 < y1):
            raise InvalidInputError("A box must satisfy x0 < x1 and y0 < y1 (pixels).")
        if not 0.0 <= self.score <= 1.0:
            raise InvalidInputError("A detection score must lie in [0, 1].")
        if self.mask is not None and self.mask.dtype != np.bool_:
            raise InvalidInputError("A detection mask must be a bool (H, W) array.")


@runtime_checkable
class Detector(Protocol):
    """Finds the phrases of a prompt in one camera frame.

    ``prompt`` is period-separated phrases (``"red cube . red sphere"``). An image-only
    detector reads ``observation.rgb``; others may also use its depth and points. Returns every
    candidate it finds, any order, several per phrase allowed; an empty list when none.
    """

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        """2D detections of the prompt's phrases in ``observation``."""
        ...


@dataclass(frozen=True, eq=False)
class FrameContext:
    """What perception knows about a frame besides its pixels.

    Attributes:
        plane: the support plane fitted for this frame (or agreed across cameras), ``None``
            to let the detector fit it.
        robot: ``(H, W)`` bool pixels showing the robot itself (removed), or ``None``.
        objects: nominal descriptions of the task's objects (``TaskInfo.objects``), hints
            that may be empty.
    """

    plane: SupportPlane | None = None
    robot: NDArray[np.bool_] | None = None
    objects: tuple[ObjectDescription, ...] = ()


@runtime_checkable
class ContextDetector(Protocol):
    """A detector that also reads a :class:`FrameContext` (the embedded colour detector)."""

    def detect_in(
        self, observation: Observation, prompt: str, context: FrameContext
    ) -> list[Detection2D]:
        """2D detections of the prompt's phrases, using what the context tells."""
        ...
