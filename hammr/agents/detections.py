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

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.grounded import DetectionImage, GroundedObject
from hammr.video.overlay import draw_caption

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
        u0, v0 = np.floor(box.min(axis=0)).astype(int)
        u1, v1 = np.ceil(box.max(axis=0)).astype(int)
        draw_caption(image, key, (int(u0), int(v0), int(u1), int(v1)), colour, taken)
    return DetectionImage(camera=obs.camera, png=encode_png(image))
