"""The grounded plan's image: PNG bytes that decode to exactly the image drawn."""

from __future__ import annotations

import struct
import zlib

import numpy as np

from hammr.agents.detections import encode_png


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
