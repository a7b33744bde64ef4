"""examples/custom_backend.py keeps running: a fenced backend conforms and solves a task."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_custom_backend_example_runs() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "custom_backend.py")],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "more checks passed" in out.stdout
    assert "Result:   SUCCESS (executed: yes, solved: yes)" in out.stdout
