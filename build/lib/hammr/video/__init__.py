"""Videos worth watching: H.264 MP4 written frame by frame, annotated, one or more cameras.

- :class:`VideoWriter`: frames to an H.264 MP4 (the encoder imageio-ffmpeg ships).
- :class:`EpisodeVideo`: records a simulated episode as it runs, drawing the current step, the
  located objects (boxes and labels) and the tool goal; several cameras side by side.
- :mod:`hammr.video.overlay`: the drawing, for any camera with intrinsics and a pose.
"""

from __future__ import annotations

from hammr.video.overlay import Detection3D, FrameAnnotations, draw
from hammr.video.recorder import EpisodeVideo, detections_of
from hammr.video.writer import VideoWriter

__all__ = [
    "Detection3D",
    "EpisodeVideo",
    "FrameAnnotations",
    "VideoWriter",
    "detections_of",
    "draw",
]
