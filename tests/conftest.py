"""Test-wide settings: headless CPU rendering, no network for litellm or the model hub."""

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
# A state folder for the whole run, so that module- and session-scoped fixtures (made before the
# per-test folder below) never write a key or an anchor into the user's own ~/.local/state.
os.environ["HAMMR_STATE_DIR"] = tempfile.mkdtemp(prefix="hammr-test-state-")

import pytest

atexit.register(shutil.rmtree, os.environ["HAMMR_STATE_DIR"], ignore_errors=True)


@pytest.fixture(autouse=True)
def _own_state_folder(tmp_path_factory: pytest.TempPathFactory, monkeypatch) -> None:
    """Every test gets an installation state folder of its own (key, anchors), never ~/.local."""
    monkeypatch.setenv("HAMMR_STATE_DIR", str(tmp_path_factory.mktemp("state")))
