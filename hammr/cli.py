"""The ``hammr`` command.

Subcommands:

* ``hammr demo [--out DIR] [--seed S]``: a scripted PickAndLift episode on the simulated
  robot (the ground-truth oracle, no language or perception), recorded from the front camera
  into ``DIR/demo.mp4`` with a still of the end in ``DIR/front.png``.
"""

from __future__ import annotations

import os

# Before anything can import litellm (it would fetch a price list over the network) or MuJoCo.
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from hammr.errors import HammrError

__all__ = ["build_parser", "main", "run_demo"]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number of at least 1, got {value}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a seed of 0 or more, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hammr`` command (subcommands are added here)."""
    parser = argparse.ArgumentParser(
        prog="hammr",
        description="Language-guided robot manipulation with a human approval gate.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    demo = commands.add_parser(
        "demo",
        help="run a scripted PickAndLift episode and record the front camera",
        description=(
            "Run a scripted PickAndLift episode on the simulated robot and write "
            "DIR/demo.mp4 and DIR/front.png from the front camera."
        ),
    )
    demo.add_argument("--out", default="hammr-demo", help="output folder (default: hammr-demo)")
    demo.add_argument("--seed", type=_seed, default=0, help="episode seed (default: 0)")
    demo.add_argument("--variation", type=int, default=0, help="task variation (default: 0)")
    demo.add_argument("--width", type=_positive_int, default=640, help="image width, pixels")
    demo.add_argument("--height", type=_positive_int, default=480, help="image height, pixels")
    demo.add_argument("--fps", type=_positive_int, default=25, help="video frames per second")
    demo.set_defaults(handler=_demo_command)
    return parser


def run_demo(
    out: str | Path,
    *,
    seed: int = 0,
    variation: int = 0,
    width: int = 640,
    height: int = 480,
    fps: int = 25,
) -> tuple[Path, Path, bool, str]:
    """Record a scripted PickAndLift episode.

    Returns ``(video path, image path, task succeeded, instruction)``.

    Raises:
        InvalidInputError: bad size, fps, seed or variation (from the backend).
        OSError: the video or image could not be written.
    """
    import cv2

    from hammr.sim.backend import MujocoBackend
    from hammr.sim.oracle import solve

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    video_path = folder / "demo.mp4"
    image_path = folder / "front.png"

    backend = MujocoBackend(width=width, height=height, render=True)
    try:
        info = backend.load_task("pick_and_lift", seed=seed, variation=variation)
        backend.start_recording("front", fps=float(fps))
        first = backend.get_camera_observation("front").rgb
        success, _, _ = solve(backend)
        frames = [first, *backend.stop_recording()]
        last = backend.get_camera_observation("front").rgb
        frames.append(last)
    finally:
        backend.close()

    writer = cv2.VideoWriter(
        str(video_path), cv2.VideoWriter.fourcc(*"mp4v"), float(fps), (width, height)
    )
    if not writer.isOpened():
        raise OSError(f"Could not open {video_path} for writing an MP4 video.")
    try:
        for frame in frames:
            writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    if not cv2.imwrite(str(image_path), cv2.cvtColor(last, cv2.COLOR_RGB2BGR)):
        raise OSError(f"Could not write {image_path}.")
    return video_path, image_path, success, info.descriptions[0]


def _demo_command(args: argparse.Namespace) -> int:
    video, image, success, instruction = run_demo(
        args.out,
        seed=args.seed,
        variation=args.variation,
        width=args.width,
        height=args.height,
        fps=args.fps,
    )
    print(f"task: {instruction!r} (pick_and_lift, seed {args.seed}, variation {args.variation})")
    print(f"video: {video}")
    print(f"image: {image}")
    print(f"success: {'yes' if success else 'no'}")
    return 0 if success else 1


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hammr`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except HammrError as exc:
        print(f"hammr {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
