"""Screenshots of an Xvfb screen (its ``-fbdir`` file, XWD format) and a child process that
opens hammr's MuJoCo viewer on it; used by tests/sim/test_viewer.py.

Run as a script (``python viewer_screen.py FRAMEBUFFER OUT_DIR``, with ``DISPLAY`` set): loads a
task, opens :class:`hammr.sim.viewer.SimViewer`, waits for the window to show the scene, moves
the arm, waits for the window to change, closes the viewer and waits for the screen to clear,
saving a screenshot at each point and printing what it saw as one JSON line.
"""

from __future__ import annotations

import json
import struct
import sys
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

SHOWN = 0.05
"""Share of the screen's pixels that must be lit for a window to count as shown."""


def screenshot(framebuffer: Path) -> NDArray[np.uint8]:
    """The screen now, ``(H, W, 3)`` RGB, from Xvfb's XWD framebuffer file."""
    raw = framebuffer.read_bytes()
    fields = struct.unpack(">25I", raw[:100])
    header_size, width, height, byte_order = fields[0], fields[4], fields[5], fields[7]
    bits_per_pixel, bytes_per_line, ncolors = fields[11], fields[12], fields[19]
    if bits_per_pixel != 32:
        raise ValueError(f"expected a 32-bit Xvfb screen, got {bits_per_pixel} bits a pixel")
    start = header_size + 12 * ncolors
    rows = np.frombuffer(raw, np.uint8, height * bytes_per_line, start)
    rows = rows.reshape(height, bytes_per_line)
    pixels = rows[:, : 4 * width].reshape(height, width, 4)
    rgb = pixels[..., 2::-1] if byte_order == 0 else pixels[..., 1:]  # BGRX or XRGB
    return np.ascontiguousarray(rgb)


def lit(image: NDArray[np.uint8]) -> float:
    """Share of pixels that are not black."""
    return float(np.mean(image.max(axis=2) > 0))


def changed(image: NDArray[np.uint8], before: NDArray[np.uint8]) -> float:
    """Share of pixels that differ from ``before`` by more than a little in some channel."""
    return float(np.mean(np.abs(image.astype(int) - before).max(axis=2) > 8))


def wait_for(framebuffer: Path, test, timeout: float = 60.0) -> NDArray[np.uint8] | None:
    """The first screenshot for which ``test`` holds, polled for up to ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        image = screenshot(framebuffer)
        if test(image):
            return image
        time.sleep(0.1)
    return None


def settled(framebuffer: Path, timeout: float = 60.0) -> NDArray[np.uint8] | None:
    """The screen once a window shows and stops changing (the viewer draws its first frame or
    two before its camera is aimed), polled for up to ``timeout`` s."""
    end = time.monotonic() + timeout
    before = None
    while time.monotonic() < end:
        image = screenshot(framebuffer)
        if lit(image) > SHOWN and before is not None and np.array_equal(image, before):
            return image
        before = image
        time.sleep(0.3)
    return None


def save(image: NDArray[np.uint8] | None, path: Path) -> None:
    if image is not None:
        from PIL import Image

        Image.fromarray(image).save(path)


def main(framebuffer: Path, out: Path) -> None:
    from hammr.sim import robot
    from hammr.sim.backend import MujocoBackend
    from hammr.sim.viewer import SimViewer

    backend = MujocoBackend()
    backend.load_task("reach_target", seed=0)
    report: dict[str, object] = {}
    viewer = SimViewer(backend, realtime=False)
    report["running"] = viewer.is_running()
    opened = settled(framebuffer)
    save(opened, out / "opened.png")
    report["opened_lit"] = None if opened is None else lit(opened)
    syncs = viewer.syncs
    tool = backend.get_state().tool_position
    backend.move_to_position(tool + np.array([0.0, 0.15, 0.1]), speed=0.5)
    report["synced_while_moving"] = viewer.syncs - syncs
    viewer.sync()  # the end of the move (unpaced, the last tick's update may be older)
    moved = None
    if opened is not None:
        moved = wait_for(framebuffer, lambda im: changed(im, opened) > 0.002)
    save(moved, out / "moved.png")
    report["changed"] = None if moved is None or opened is None else changed(moved, opened)
    # What the window's keys and mouse may do to the data it was given stays in the window.
    hand = backend.model.body(robot.HAND_BODY).id
    backend.data.xfrc_applied[hand] = (0.0, 0.0, 0.0, 0.0, 0.0, 1e-9)
    qpos = backend.data.qpos.copy()
    viewer.shown_data.qpos[:] = 0.0  # as the window's Backspace (reset) would
    viewer.sync()
    report["simulation_kept"] = bool(
        np.array_equal(backend.data.qpos, qpos) and backend.data.xfrc_applied[hand, 5] == 1e-9
    )
    report["window_restored"] = bool(np.array_equal(viewer.shown_data.qpos, qpos))
    viewer.close()
    report["running_after_close"] = viewer.is_running()
    cleared = wait_for(framebuffer, lambda im: lit(im) == 0.0)
    report["cleared"] = cleared is not None
    backend.close()
    print(json.dumps(report), flush=True)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
