"""The image a person approves from: a camera frame with the located objects drawn on it.

Each located object's box (its centre, extents and yaw, robot base frame) is projected into the
camera through the observation's own intrinsics and pose, its outline drawn and captioned with
the object's key (``"red cube#2"``), the name the grounded plan's table and steps give it, in
the outline's colour; the result is a :class:`~hammr.grounded.DetectionImage` (PNG). Nothing
here knows a size or colour of any scene.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.grounded import DetectionImage, GroundedObject
from hammr.video.overlay import draw_label, text_scale

__all__ = ["detection_image", "encode_png"]

_PALETTE = ((255, 0, 255), (0, 255, 255), (255, 255, 0), (255, 128, 0), (0, 128, 255))
"""Outline colours, one per object in turn (chosen to stand out, not to name anything)."""


def encode_png(rgb: NDArray[np.uint8]) -> bytes:
    """An ``(H, W, 3)`` uint8 image as PNG bytes (8-bit RGB, no filtering)."""
    image = np.ascontiguousarray(rgb, dtype=np.uint8)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError("encode_png needs an (H, W, 3) image")
    h, w = image.shape[:2]
    rows = np.zeros((h, 1 + 3 * w), dtype=np.uint8)  # each row: filter type 0, then its pixels
    rows[:, 1:] = image.reshape(h, 3 * w)
    raw = rows.tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        body = tag + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 1))  # the fastest level: a third of level 6's time
        + chunk(b"IEND", b"")
    )


def _corners(obj: GroundedObject) -> NDArray[np.float64]:
    """The 8 corners of the object's box, base frame, m."""
    half = np.asarray(obj.size, dtype=float) / 2.0
    yaw = obj.yaw or 0.0
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return np.asarray(obj.position, dtype=float) + (signs * half) @ rot.T


def _project(obs: Observation, points: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Pixel ``(u, v)`` of each point, or ``None`` when any lies behind the camera."""
    T_camera_base = np.linalg.inv(np.asarray(obs.T_base_camera, dtype=float))
    p_camera = points @ T_camera_base[:3, :3].T + T_camera_base[:3, 3]
    if np.any(p_camera[:, 2] <= 1e-6):
        return None
    uvw = p_camera @ np.asarray(obs.intrinsics, dtype=float).T
    return uvw[:, :2] / uvw[:, 2:3]


def _rectangle(image: NDArray[np.uint8], box: NDArray[np.float64], colour: tuple[int, ...]) -> bool:
    """The box's outline, 2 pixels wide, clipped to the image; whether any of it is inside."""
    h, w = image.shape[:2]
    u0, v0 = np.floor(box.min(axis=0)).astype(int)
    u1, v1 = np.ceil(box.max(axis=0)).astype(int)
    u0, u1 = max(u0, 0), min(u1, w - 1)
    v0, v1 = max(v0, 0), min(v1, h - 1)
    if u0 > u1 or v0 > v1:
        return False
    for t in range(2):  # 2-pixel lines
        image[min(v0 + t, v1), u0 : u1 + 1] = colour
        image[max(v1 - t, v0), u0 : u1 + 1] = colour
        image[v0 : v1 + 1, min(u0 + t, u1)] = colour
        image[v0 : v1 + 1, max(u1 - t, u0)] = colour
    return True


def _caption(
    image: NDArray[np.uint8],
    text: str,
    box: NDArray[np.float64],
    colour: tuple[int, ...],
    taken: list[tuple[int, int, int, int]],
) -> None:
    """``text`` just above the box's top-left corner, else just below the box, else higher
    up: the first place inside the image that no caption in ``taken`` (pixel rectangles
    ``(u0, v0, u1, v1)``) covers, which it then joins."""
    h, w = image.shape[:2]
    scale = text_scale(w, h)
    (text_w, text_h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    line = text_h + base + 3
    u0, v0 = np.floor(box.min(axis=0)).astype(int)
    v1 = int(np.ceil(box.max(axis=0)[1]))
    u = min(max(int(u0), 1), max(w - text_w - 2, 1))
    above = int(v0) - base - 2
    baselines = [above, v1 + text_h + 3, *(above - k * line for k in range(1, 4))]
    inside = [v for v in baselines if v - text_h >= 1 and v + base < h] or [
        min(max(above, text_h + 1), h - base - 1)
    ]

    def rect(v: int) -> tuple[int, int, int, int]:
        return (u - 1, v - text_h - 1, u + text_w + 1, v + base + 1)

    def free(r: tuple[int, int, int, int]) -> bool:
        return all(r[2] < o[0] or o[2] < r[0] or r[3] < o[1] or o[3] < r[1] for o in taken)

    v = next((v for v in inside if free(rect(v))), inside[0])
    taken.append(rect(v))
    draw_label(image, text, (u, v), scale, colour)


def detection_image(obs: Observation, objects: Sequence[GroundedObject]) -> DetectionImage:
    """``obs``'s RGB image with each object's projected box outlined and captioned with its key.

    Every outline is drawn before any caption, so that no box is drawn over another's key.
    """
    image = np.array(obs.rgb, dtype=np.uint8, copy=True)
    drawn = []
    for i, obj in enumerate(objects):
        box = _project(obs, _corners(obj))
        if box is not None:
            colour = _PALETTE[i % len(_PALETTE)]
            if _rectangle(image, box, colour):
                drawn.append((obj.key, box, colour))
    taken: list[tuple[int, int, int, int]] = []
    for key, box, colour in drawn:
        _caption(image, key, box, colour, taken)
    return DetectionImage(camera=obs.camera, png=encode_png(image))
