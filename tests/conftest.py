"""Test-wide settings: headless CPU rendering, no network for litellm or the model hub."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")

import pytest


@pytest.fixture(autouse=True)
def _own_state_folder(tmp_path_factory: pytest.TempPathFactory, monkeypatch) -> None:
    """Every test gets an installation state folder of its own (key, anchors), never ~/.local."""
    monkeypatch.setenv("HAMMR_STATE_DIR", str(tmp_path_factory.mktemp("state")))
