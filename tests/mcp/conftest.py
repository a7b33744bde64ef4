"""Helpers for starting ``python -m hammr.mcp`` as a subprocess in the tests."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

MANUAL = "--manual=-0.1:0.8,-0.8:0.8,0.0:0.7"
"""A manual session as large as the simulated arm's workspace (base frame, m)."""


def server_env() -> dict[str, str]:
    """The environment a server subprocess needs (the SDK passes only a few variables on)."""
    keep = ("PATH", "HOME", "MUJOCO_GL", "LITELLM_LOCAL_MODEL_COST_MAP", "HF_HUB_OFFLINE")
    keep += ("HAMMR_STATE_DIR",)  # the test's own state folder: installation key, anchors
    env = {k: os.environ[k] for k in keep if k in os.environ}
    here = str(Path(__file__).resolve().parent)  # for operator_stub
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT), here, *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    env.setdefault("MUJOCO_GL", "egl")
    return env


@pytest.fixture
def audit_file(tmp_path: Path) -> Path:
    return tmp_path / "audit.jsonl"
