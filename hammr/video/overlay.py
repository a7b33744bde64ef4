"""What a video frame shows on top of the camera image: the step, the detections, the tool goal.

Positions come in the robot base frame (metres) and are projected with the camera's intrinsics
``K`` and pose ``T_base_camera`` (OpenCV axes: x right, y down, z forward), so the drawing follows
any camera, the moving wrist camera included.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Detection3D",
    "FrameAnnotations",
    "box_corners",
    "draw",
    "draw_caption",
    "draw_label",
    "project",
    "text_scale",
]

_BOX = (60, 220, 60)
_GOAL = (255, 64, 255)
_TEXT = (255, 255, 255)
_BANNER = (0, 0, 0)
_FONT = cv2.FONT_HERSHEY_SIMPLEX


@dataclass(frozen=True)
class Detection3D:
    """One located object to outline (robot base frame).

    Attributes:
        label: text beside the box, e.g. ``"red cube 0.93"``.
        center: ``(3,)`` box centre, m.
        size: ``(3,)`` extents along the box's own x, y, z, m.
        yaw: rotation of the box about +z, rad.
    """

    label: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0


@dataclass(frozen=True)
class FrameAnnotations:
    """Everything drawn on one frame.

    Attributes:
        title: the top line (e.g. the current step).
        detections: located objects to outline.
        goal: the tool goal, ``(3,)`` base frame, m, or ``None``.
        footer: the bottom line (e.g. robot time), or ``""``.
    """

    title: str = ""
    detections: tuple[Detection3D, ...] = ()
    goal: tuple[float, float, float] | None = None
    footer: str = ""


def box_corners(det: Detection3D) -> NDArray[np.float64]:
    """``(8, 3)`` corners of ``det``'s box, base frame, m."""
    half = np.asarray(det.size, dtype=float) / 2.0
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    c, s = np.cos(det.yaw), np.sin(det.yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(det.center, dtype=float) + (signs * half) @ rotation.T


def project(
    points: NDArray[np.float64], K: NDArray[np.float64], T_base_camera: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Pixel coordinates ``(N, 2)`` of base-frame ``points`` ``(N, 3)`` and which lie in front."""
    R, t = T_base_camera[:3, :3], T_base_camera[:3, 3]
    p_camera = (np.asarray(points, dtype=float) - t) @ R
    z = p_camera[:, 2]
    front = z > 1e-3
    safe = np.where(front, z, 1.0)
    u = K[0, 0] * p_camera[:, 0] / safe + K[0, 2]
    v = K[1, 1] * p_camera[:, 1] / safe + K[1, 2]
    return np.stack([u, v], axis=1), front


def text_scale(width: int, height: int) -> float:
    """The font scale labels are drawn at on a ``width`` x ``height`` pixel image."""
    return max(0.35, min(width, height) / 900.0)


def draw(
    frame: NDArray[np.uint8],
    notes: FrameAnnotations,
    K: NDArray[np.float64],
    T_base_camera: NDArray[np.float64],
) -> NDArray[np.uint8]:
    """``frame`` with ``notes`` drawn on it (in place; also returned)."""
    height, width = frame.shape[:2]
    scale = text_scale(width, height)
    thick = max(1, round(scale * 2))
    boxes = []
    for det in notes.detections:
        uv, front = project(box_corners(det), K, T_base_camera)
        if not front.all():
            continue
        x0, y0 = np.floor(uv.min(axis=0)).astype(int)
        x1, y1 = np.ceil(uv.max(axis=0)).astype(int)
        if x1 < 0 or y1 < 0 or x0 >= width or y0 >= height:
            continue
        cv2.rectangle(frame, (int(x0), int(y0)), (int(x1), int(y1)), _BOX, thick)
        boxes.append((det.label, (int(x0), int(y0), int(x1), int(y1))))
    taken: list[tuple[int, int, int, int]] = []
    for label, box in boxes:  # after every box, so that no box is drawn over a label
        draw_caption(frame, label, box, _BOX, taken)
    if notes.goal is not None:
        uv, front = project(np.asarray([notes.goal], dtype=float), K, T_base_camera)
        if front[0]:
            u, v = (round(c) for c in uv[0])
            size = max(6, round(10 * scale * 2))
            cv2.drawMarker(frame, (u, v), _GOAL, cv2.MARKER_CROSS, size, thick)
            cv2.circle(frame, (u, v), size // 2 + 2, _GOAL, thick)
    if notes.title:
        _banner(frame, notes.title, top=True, scale=scale)
    if notes.footer:
        _banner(frame, notes.footer, top=False, scale=scale)
    return frame


_AROUND = tuple((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)
"""Pixel offsets the outline is stamped at: the eight neighbours."""


def draw_label(
    frame: NDArray[np.uint8], text: str, at: tuple[int, int], scale: float, color: Sequence[int]
) -> None:
    """``text`` in ``color`` with a dark 1-pixel outline, baseline starting at pixel ``at``.

    The outline is the same 1-pixel text stamped one pixel around, never text drawn thicker:
    opencv 5 lays thicker text out wider (its glyph advance grows with the thickness), so a
    thick outline drifts off the text it outlines; stamped, the two share their extent with
    every opencv.
    """
    u, v = at
    for dx, dy in _AROUND:
        cv2.putText(frame, text, (u + dx, v + dy), _FONT, scale, _BANNER, 1, cv2.LINE_AA)
    cv2.putText(frame, text, at, _FONT, scale, tuple(color), 1, cv2.LINE_AA)


def draw_caption(
    frame: NDArray[np.uint8],
    text: str,
    box: tuple[int, int, int, int],
    color: Sequence[int],
    taken: list[tuple[int, int, int, int]],
) -> None:
    """``text`` beside the pixel box ``(u0, v0, u1, v1)``: just above its top-left corner,
    else just below it, else higher up, at the first place inside the frame that no caption
    in ``taken`` (pixel rectangles of the same form) covers; its own rectangle joins
    ``taken``. Where every place is covered, the first inside the frame is used."""
    height, width = frame.shape[:2]
    scale = text_scale(width, height)
    (text_w, text_h), base = cv2.getTextSize(text, _FONT, scale, 1)
    u0, v0, _u1, v1 = box
    u = min(max(u0, 1), max(width - text_w - 2, 1))
    above = v0 - base - 2
    line = text_h + base + 3
    baselines = [above, v1 + text_h + 3, *(above - k * line for k in range(1, 4))]
    inside = [v for v in baselines if v - text_h >= 1 and v + base < height] or [
        min(max(above, text_h + 1), height - base - 1)
    ]

    def rect(v: int) -> tuple[int, int, int, int]:
        return (u - 1, v - text_h - 1, u + text_w + 1, v + base + 1)

    def free(r: tuple[int, int, int, int]) -> bool:
        return all(r[2] < o[0] or o[2] < r[0] or r[3] < o[1] or o[3] < r[1] for o in taken)

    v = next((v for v in inside if free(rect(v))), inside[0])
    taken.append(rect(v))
    draw_label(frame, text, (u, v), scale, color)


def _banner(frame: NDArray[np.uint8], text: str, *, top: bool, scale: float) -> None:
    height, _width = frame.shape[:2]
    (_, text_h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    band = text_h + base + 8
    y0, y1 = (0, band) if top else (height - band, height)
    region = frame[y0:y1]
    region[:] = (region.astype(np.uint16) * 2 // 5).astype(np.uint8)  # darken, stay legible
    cv2.putText(
        frame,
        text,
        (6, y1 - base - 4),
        cv2.FONT_HERSHEY_SIMPLEX,
        scale,
        _TEXT,
        1,
        cv2.LINE_AA,
    )
