"""Benchmark: what encoding, overlays and writing add to the rendering cost of a frame.

``python -m hammr.video.bench --frames 100 [--width 640 --height 480] [--out DIR]``

Renders the front camera of a PickAndLift scene ``--frames`` times (the cost a video pays anyway)
and, separately, draws the annotations on each rendered frame and sends it to the H.264 encoder.
Prints milliseconds per frame for both and their ratio, and the memory growth while writing.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints one line per figure."""
    from hammr.sim import MujocoBackend
    from hammr.video.overlay import Detection3D, FrameAnnotations, draw
    from hammr.video.writer import VideoWriter

    parser = argparse.ArgumentParser(prog="python -m hammr.video.bench", description=__doc__)
    parser.add_argument("--frames", type=int, default=100, help="frames to render and write")
    parser.add_argument("--width", type=int, default=640, help="image width, pixels")
    parser.add_argument("--height", type=int, default=480, help="image height, pixels")
    parser.add_argument("--out", default=None, help="folder for the video (default: temporary)")
    args = parser.parse_args(argv)

    backend = MujocoBackend(width=args.width, height=args.height)
    backend.load_task("pick_and_lift", seed=0, variation=0)
    rig, data = backend.camera_rig, backend.data
    K = rig.intrinsics("front")
    T = rig.T_base_camera("front", data)
    notes = FrameAnnotations(
        "step 3/9: move_to red cube",
        (
            Detection3D("red cube 0.97", (0.55, 0.0, 0.025), (0.05, 0.05, 0.05), 0.3),
            Detection3D("lime cube 0.91", (0.45, 0.15, 0.025), (0.05, 0.05, 0.05), -0.2),
        ),
        (0.55, 0.0, 0.2),
        "front  t = 1.23 s",
    )
    rig.picture("front", data)  # warm up the renderer
    render_s = 0.0
    write_s = 0.0
    folder = Path(args.out) if args.out else Path(tempfile.mkdtemp())
    path = folder / "bench.mp4"
    rss_start = 0
    with VideoWriter(path, fps=25) as writer:
        for i in range(args.frames):
            t = time.perf_counter()
            frame = rig.picture("front", data)
            render_s += time.perf_counter() - t
            t = time.perf_counter()
            draw(frame, notes, K, T)
            writer.write(frame)
            write_s += time.perf_counter() - t
            if i == 9:
                rss_start = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = time.perf_counter()
    close_s = time.perf_counter() - t
    rss_end = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    backend.close()
    n = args.frames
    render_ms = 1000 * render_s / n
    added_ms = 1000 * (write_s + close_s) / n
    print(f"frames: {n} at {args.width} x {args.height}, file {path} ({path.stat().st_size} bytes)")
    print(f"render: {render_ms:.1f} ms/frame")
    print(f"overlay + encode + write (incl. closing the file): {added_ms:.1f} ms/frame")
    print(f"added / render: {100 * added_ms / render_ms:.1f} %")
    print(f"peak RSS growth after frame 10: {(rss_end - rss_start) / 1024:.1f} MB")
    _ = np  # numpy is imported for the frame type
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
