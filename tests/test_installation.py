"""The installation's state folder and key."""

from __future__ import annotations

import stat
from pathlib import Path

import pytest

from hammr.errors import InvalidInputError
from hammr.installation import STATE_ENV, installation_key, state_dir


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    where = tmp_path / "state"
    monkeypatch.setenv(STATE_ENV, str(where))
    return where


def test_key_is_made_once_with_mode_0600(folder: Path) -> None:
    assert installation_key(create=False) is None
    key = installation_key()
    assert key is not None and len(key) == 32
    assert installation_key() == key
    assert stat.S_IMODE((folder / "key").stat().st_mode) == 0o600
    assert stat.S_IMODE(state_dir().stat().st_mode) == 0o700


def test_a_key_others_can_read_is_refused(folder: Path) -> None:
    installation_key()
    (folder / "key").chmod(0o644)
    with pytest.raises(InvalidInputError, match="chmod 600"):
        installation_key()


def test_a_damaged_key_is_refused(folder: Path) -> None:
    installation_key()
    (folder / "key").write_text("not hex\n")
    with pytest.raises(InvalidInputError, match="damaged"):
        installation_key()


def test_a_state_path_that_is_a_file_is_refused(tmp_path: Path, monkeypatch) -> None:
    where = tmp_path / "file"
    where.write_text("")
    monkeypatch.setenv(STATE_ENV, str(where))
    with pytest.raises(InvalidInputError, match="not a folder"):
        state_dir()
