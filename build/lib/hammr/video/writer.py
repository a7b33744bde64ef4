"""H.264 MP4 files that browsers play, written one frame at a time (memory stays flat).

The encoder is the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships (with libx264), so no
system ffmpeg is needed. Frames go to it through a pipe as they come; nothing is buffered here.
Output: H.264 (libx264, ``veryfast`` preset), yuv420p, ``+faststart`` so playback starts before
the file has loaded.
"""

from __future__ import annotations

import os
from collections.abc import Generator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError

__all__ = ["VideoWriter"]


class VideoWriter:
    """Writes RGB frames of one size to an H.264 MP4 file.

    Args:
        path: the ``.mp4`` file (its folder must exist).
        fps: frames per second of the video, in [1, 100].
        quality: encoder quality, 0 (worst) to 10 (best).

    Frames are ``(H, W, 3)`` uint8 RGB, all of the first frame's size; odd sizes are padded by one
    black pixel (H.264's yuv420p needs even sizes). Use as a context manager or call
    :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike[str], *, fps: float = 25.0, quality: float = 6):
        if not isinstance(fps, (int, float)) or isinstance(fps, bool) or not 1 <= fps <= 100:
            raise InvalidInputError(f"fps must be a number from 1 to 100, got {fps!r}.")
        self.path = Path(path)
        self.fps = float(fps)
        self.quality = quality
        self.frames = 0
        self._size: tuple[int, int] | None = None
        self._encoder: Generator[Any, Any, None] | None = None

    def _open(self, width: int, height: int) -> None:
        import imageio_ffmpeg

        self._size = (width, height)
        self._encoder = imageio_ffmpeg.write_frames(
            str(self.path),
            (width + width % 2, height + height % 2),
            fps=self.fps,
            codec="libx264",
            quality=self.quality,
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=["-preset", "veryfast", "-movflags", "+faststart"],
        )
        self._encoder.send(None)

    def write(self, frame: NDArray[np.uint8]) -> None:
        """Encode one ``(H, W, 3)`` uint8 RGB frame."""
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise InvalidInputError(
                f"A frame must be (H, W, 3) uint8 RGB, got {frame.shape} {frame.dtype}."
            )
        height, width = frame.shape[:2]
        if self._encoder is None:
            self._open(width, height)
        if self._size != (width, height):
            raise InvalidInputError(
                f"Every frame must be of the first frame's size {self._size}, got "
                f"{(width, height)}."
            )
        if width % 2 or height % 2:
            frame = np.pad(frame, ((0, height % 2), (0, width % 2), (0, 0)))
        assert self._encoder is not None
        self._encoder.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        """Finish the file (idempotent). A writer that got no frame writes no file."""
        if self._encoder is not None:
            encoder, self._encoder = self._encoder, None
            encoder.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
