"""The audit log of a server that holds a robot: keyed by default, in the state folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hammr.audit import KEY_ENV, AuditLog, verify
from hammr.errors import InvalidInputError
from hammr.installation import installation_key, state_dir
from hammr.server_audit import UNKEYED_EVENT, note_key, open_server_audit, server_key

KEY = "a key of at least sixteen bytes"


@pytest.fixture(autouse=True)
def _no_key_in_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)


def test_by_default_the_log_is_keyed_with_the_installation_key_in_the_state_folder() -> None:
    log, choice = open_server_audit(None, server="mcp")
    log.record("note", text="first")
    assert log.keyed and choice.key == installation_key()
    assert log.path.parent == state_dir() / "audit" and log.path.name.startswith("mcp-")
    assert verify(log.path, key=installation_key()).ok
    assert not verify(log.path, key=KEY).ok
    assert verify(log.path).ok  # verify finds the installation key by itself


def test_the_environment_key_comes_before_the_installation_key(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(KEY_ENV, KEY)
    log, choice = open_server_audit(tmp_path / "a.jsonl", server="console")
    log.record("note", text="first")
    assert choice.key == KEY.encode() and KEY_ENV in choice.source
    assert verify(log.path, key=KEY).ok


def test_an_unkeyed_log_is_the_operators_explicit_choice_and_is_recorded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log, choice = open_server_audit(tmp_path / "a.jsonl", server="mcp", unkeyed=True)
    note_key(log, choice, server="mcp")
    assert not log.keyed and log.anchor_path is not None
    records = [json.loads(line) for line in log.path.read_text().splitlines()]
    assert records[0]["event"] == UNKEYED_EVENT and "mac" not in records[0]
    assert verify(log.path).ok and verify(log.path).anchor is not None
    monkeypatch.setenv(KEY_ENV, KEY)
    with pytest.raises(InvalidInputError, match="contradict"):
        server_key(unkeyed=True)


def test_an_unkeyed_log_from_before_is_refused_by_a_keyed_server(tmp_path: Path) -> None:
    old = AuditLog(tmp_path / "a.jsonl")
    old.record("note", text="written unkeyed")
    with pytest.raises(InvalidInputError, match="no HMAC"):
        open_server_audit(old.path, server="mcp")
