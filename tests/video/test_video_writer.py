"""H.264 MP4 written frame by frame."""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.video import VideoWriter


def _probe(path: Path) -> tuple[dict, list[np.ndarray]]:
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8) for f in reader]
    return meta, frames


def test_frames_become_an_h264_file_of_their_size_and_rate(tmp_path: Path) -> None:
    path = tmp_path / "v.mp4"
    with VideoWriter(path, fps=10) as writer:
        for i in range(12):
            writer.write(np.full((48, 64, 3), 20 * i, np.uint8))
    assert writer.frames == 12
    meta, frames = _probe(path)
    assert meta["codec"].startswith("h264") and meta["size"] == (64, 48)
    assert meta["fps"] == 10 and len(frames) == 12
    last = frames[-1].reshape(48, 64, 3)
    assert abs(int(last.mean()) - 220) < 8  # the content survives encoding


def test_odd_sizes_are_padded_to_even(tmp_path: Path) -> None:
    path = tmp_path / "odd.mp4"
    with VideoWriter(path, fps=5) as writer:
        writer.write(np.zeros((33, 45, 3), np.uint8))
    meta, _ = _probe(path)
    assert meta["size"] == (46, 34)


def test_bad_frames_and_rates_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError):
        VideoWriter(tmp_path / "x.mp4", fps=0)
    writer = VideoWriter(tmp_path / "x.mp4")
    with pytest.raises(InvalidInputError):
        writer.write(np.zeros((8, 8), np.uint8))
    writer.write(np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(InvalidInputError):
        writer.write(np.zeros((16, 8, 3), np.uint8))
    writer.close()
