"""MuJoCo's viewer on the simulated scene (``hammr run --viewer``, :class:`SimViewer`).

The window tests run under Xvfb (a virtual X display, its screen read back from the file Xvfb
keeps it in) in a child process each, so that GLFW's connection to the display ends with them.
They are skipped where Xvfb is missing, unless HAMMR_REQUIRE_VIEWER=1 (CI sets it after
installing Xvfb), then they fail instead. The refusals need no display.
"""

from __future__ import annotations

import importlib.util
import json
import os
import select
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hammr.cli import main
from hammr.errors import BackendError, InvalidInputError
from hammr.sim.backend import MujocoBackend
from hammr.sim.viewer import SimViewer, check_viewer

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
REQUIRED = os.environ.get("HAMMR_REQUIRE_VIEWER") == "1"
WAIT_S = 240.0
"""How long a test waits for a child process at most (a generous bound, not a timing test)."""

_spec = importlib.util.spec_from_file_location("viewer_screen", HERE / "viewer_screen.py")
assert _spec is not None and _spec.loader is not None
screen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(screen)


@pytest.fixture
def xvfb(tmp_path: Path) -> Iterator[tuple[str, Path]]:
    """A virtual display of its own: ``(DISPLAY, the file holding its screen)``."""
    if shutil.which("Xvfb") is None:
        if REQUIRED:
            raise RuntimeError("HAMMR_REQUIRE_VIEWER=1 but Xvfb is missing (apt-get install xvfb)")
        pytest.skip("Xvfb is not installed")
    fbdir = tmp_path / "fb"
    fbdir.mkdir()
    read, write = os.pipe()
    server = subprocess.Popen(
        [
            *("Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-br"),
            *("-fbdir", str(fbdir), "-nolisten", "tcp"),
        ],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    try:
        ready, _, _ = select.select([read], [], [], 60.0)
        assert ready, "Xvfb did not start"
        number = os.read(read, 64).decode().strip()
        assert number.isdigit(), f"Xvfb did not say its display: {number!r}"
        yield f":{number}", fbdir / "Xvfb_screen0"
    finally:
        os.close(read)
        server.terminate()
        server.wait(timeout=30)


def _env(display: str) -> dict[str, str]:
    env = dict(os.environ, DISPLAY=display, PYTHONPATH=str(ROOT))
    env.pop("WAYLAND_DISPLAY", None)
    return env


def test_the_viewer_shows_the_scene_follows_the_simulation_and_closes(
    xvfb: tuple[str, Path], tmp_path: Path
) -> None:
    display, framebuffer = xvfb
    child = subprocess.run(
        [sys.executable, str(HERE / "viewer_screen.py"), str(framebuffer), str(tmp_path)],
        env=_env(display),
        capture_output=True,
        text=True,
        timeout=WAIT_S,
    )
    assert child.returncode == 0, child.stderr[-3000:]
    seen = json.loads(child.stdout.strip().splitlines()[-1])
    assert seen["running"] is True
    assert seen["opened_lit"] is not None and seen["opened_lit"] > screen.SHOWN, seen
    assert (tmp_path / "opened.png").exists()
    assert seen["synced_while_moving"] > 0, "the window was not updated while the arm moved"
    assert seen["changed"] is not None, "the window did not change as the arm moved"
    assert seen["simulation_kept"] is True, "the window's data reached the simulation"
    assert seen["window_restored"] is True
    assert seen["running_after_close"] is False
    assert seen["cleared"] is True, "the window stayed open after close()"


def test_hammr_run_viewer_shows_the_run_and_closes_at_the_end(
    xvfb: tuple[str, Path], tmp_path: Path
) -> None:
    display, framebuffer = xvfb
    command = "from hammr.cli import main; raise SystemExit(main())"
    argv = ["run", "reach the red target", "--yes", "--seed", "0", "--viewer"]
    run = subprocess.Popen(
        [sys.executable, "-c", command, *argv],
        env=_env(display),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    frames: list[np.ndarray] = []
    end = time.monotonic() + WAIT_S
    while run.poll() is None and time.monotonic() < end:
        image = screen.screenshot(framebuffer)
        if screen.lit(image) > screen.SHOWN and not any(np.array_equal(image, f) for f in frames):
            frames.append(image)
        time.sleep(0.1)
    out, err = run.communicate(timeout=WAIT_S)
    assert run.returncode == 0, out[-2000:] + err[-3000:]  # 0: the task was solved
    assert frames, "no window showed the scene during the run"
    screen.save(frames[-1], tmp_path / "run.png")
    # Two frames differ as the viewer aims its camera; the rest as the arm moves.
    assert len(frames) >= 5, "the window did not follow the arm as it moved"
    assert screen.lit(screen.screenshot(framebuffer)) == 0.0, "the window outlived the run"


def test_without_a_display_hammr_run_viewer_refuses_before_anything_runs(
    monkeypatch, capsys
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "reach the red target", "--yes", "--viewer"]) == 2
    out, err = capsys.readouterr()
    assert out == "", "something was planned or printed before the refusal"
    assert err.count("\n") == 1 and "no display" in err and "--video" in err, err


def test_a_display_that_does_not_answer_is_refused_with_what_to_do(monkeypatch) -> None:
    monkeypatch.setenv("DISPLAY", ":987")  # no X server there
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(BackendError, match="could not open the display :987"):
        check_viewer()


def test_the_viewer_shows_only_the_simulator_and_only_a_loaded_task() -> None:
    with pytest.raises(InvalidInputError, match="simulated scene only"):
        SimViewer(object())
    backend = MujocoBackend(render=False)
    try:
        with pytest.raises(BackendError):
            SimViewer(backend)
        backend.load_task("reach_target", seed=0)
        with pytest.raises(InvalidInputError, match="fps"):
            SimViewer(backend, fps=0)
        with pytest.raises(InvalidInputError, match="realtime"):
            SimViewer(backend, realtime="yes")  # type: ignore[arg-type]
    finally:
        backend.close()
