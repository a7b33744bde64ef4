"""The grounded plan's image: PNG bytes that decode to exactly the image drawn, boxes captioned."""

from __future__ import annotations

import struct
import zlib

import cv2
import numpy as np

from hammr.agents.detections import detection_image, encode_png
from hammr.backend import Observation
from hammr.grounded import GroundedObject
from hammr.video.overlay import Detection3D, box_corners, project


def _decode(png: bytes) -> tuple[tuple[int, ...], bytes]:
    """(IHDR fields, decompressed IDAT) of an unfiltered 8-bit RGB PNG; checks every CRC."""
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    at, header, data = 8, (), b""
    while at < len(png):
        (length,) = struct.unpack(">I", png[at : at + 4])
        tag, body = png[at + 4 : at + 8], png[at + 8 : at + 8 + length]
        (crc,) = struct.unpack(">I", png[at + 8 + length : at + 12 + length])
        assert crc == zlib.crc32(tag + body)
        if tag == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            data += body
        at += 12 + length
    return header, zlib.decompress(data)


def test_the_png_decodes_to_the_image_row_by_row() -> None:
    rng = np.random.default_rng(4)
    image = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    header, raw = _decode(encode_png(image))
    assert header == (53, 37, 8, 2, 0, 0, 0)
    expected = b"".join(b"\x00" + image[row].tobytes() for row in range(37))  # filter 0 rows
    assert raw == expected
    view = image[:, ::-1]  # a strided view is written as the image it shows
    assert _decode(encode_png(view))[1] == b"".join(b"\x00" + r.tobytes() for r in view)


# A camera 1 m above the base origin looking straight down (OpenCV axes: z forward = -z base).
_K = np.array([[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]])
_T = np.array(
    [[0.0, -1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 1.0], [0.0, 0.0, 0.0, 1.0]]
)


def _cube(key: str, x: float, y: float) -> GroundedObject:
    phrase, number = key.split("#")
    return GroundedObject(
        key=key,
        phrase=phrase,
        instance=int(number) - 1,
        position=(x, y, 0.025),
        top_z=0.05,
        size=(0.05, 0.05, 0.05),
        yaw=0.0,
        confidence=0.9,
    )


def _drawn(objects: list[GroundedObject]) -> np.ndarray:
    h, w = 480, 640
    obs = Observation(
        camera="front",
        rgb=np.full((h, w, 3), 100, np.uint8),
        depth=np.ones((h, w), np.float32),
        points=np.zeros((h, w, 3), np.float32),
        intrinsics=_K,
        T_base_camera=_T,
    )
    image = detection_image(obs, objects)
    assert image.camera == "front"
    bgr = cv2.imdecode(np.frombuffer(image.png, np.uint8), cv2.IMREAD_COLOR)
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))


def _caption(image: np.ndarray, obj: GroundedObject) -> tuple[np.ndarray, int]:
    """Where, in the rows just above ``obj``'s box, pixels take the box's own colour."""
    uv, _ = project(box_corners(Detection3D("", obj.position, obj.size)), _K, _T)
    (u0, v0), (u1, _v1) = np.floor(uv.min(axis=0)).astype(int), np.ceil(uv.max(axis=0))
    outline = image[int(v0) + 1, int(u0) + 5].astype(int)  # a pixel of the box's top edge
    assert np.abs(outline - 100).max() > 100  # the box is drawn, in a colour of its own
    above = image[max(0, int(v0) - 30) : int(v0) - 1].astype(int)
    mine = np.abs(above - outline).max(axis=2) < 60
    return mine, int(u1 - u0)


def test_each_box_is_captioned_with_the_key_of_its_row_in_the_table() -> None:
    # "stack 2 red blocks": the approver tells red cube#1 from red cube#2 by their captions.
    one, two = _cube("red cube#1", 0.1, 0.2), _cube("red cube#2", -0.1, -0.2)
    image = _drawn([one, two])
    first, box_width = _caption(image, one)
    second, _ = _caption(image, two)
    for caption in (first, second):
        columns = np.flatnonzero(caption.any(axis=0))
        assert columns.size and columns.max() - columns.min() > 2 * box_width  # text, not a box
    # The same boxes under other keys: a longer key, a longer caption; another number, another
    # caption.
    longer = _drawn([one.model_copy(update={"key": "red cube#1 of the pair"}), two])
    wider, _ = _caption(longer, one)
    assert np.flatnonzero(wider.any(axis=0)).size > np.flatnonzero(first.any(axis=0)).size
    renamed = _drawn([one.model_copy(update={"key": "red cube#2"}), two])
    assert not np.array_equal(_caption(renamed, one)[0], first)
