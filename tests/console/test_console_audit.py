"""The console's audit log: keyed and in the state folder by default, shown by its API."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hammr.audit import KEY_ENV, verify
from hammr.console.server import build_console, console_audit
from hammr.installation import installation_key, state_dir
from hammr.server_audit import UNKEYED_EVENT


@pytest.fixture(autouse=True)
def _no_key_in_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)


def _still_robot() -> object:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "mcp"))
    import operator_stub

    return operator_stub.robot()


def test_the_consoles_log_is_keyed_and_in_the_state_folder_by_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    log, choice = console_audit(None)
    log.record("note", text="first")
    assert log.keyed and choice.key == installation_key()
    assert log.path.parent == state_dir() / "audit" and log.path.name.startswith("console-")
    assert list(tmp_path.iterdir()) == []  # nothing in the current folder
    assert verify(log.path, key=installation_key()).ok


def test_the_console_shows_its_logs_key_and_anchor(tmp_path: Path) -> None:
    console = build_console(tmp_path / "audit.jsonl", backend=_still_robot(), task=None)
    try:
        console.stop("alice")  # a record
        status = console.status()["audit"]
        trail = console.audit_trail()
    finally:
        console.close()
    assert status["path"] == str(tmp_path / "audit.jsonl") and status["keyed"]
    assert status["anchored"] and status["records"] >= 1 and len(status["head"]) == 64
    assert trail["verified"] and trail["keyed"] and trail["anchored"]
    assert trail["anchor"] == str(console.audit.anchor_path)


def test_an_unkeyed_console_log_is_recorded(tmp_path: Path) -> None:
    console = build_console(
        tmp_path / "audit.jsonl", audit_unkeyed=True, backend=_still_robot(), task=None
    )
    console.close()
    records = [json.loads(line) for line in (tmp_path / "audit.jsonl").read_text().splitlines()]
    unkeyed = [r for r in records if r["event"] == UNKEYED_EVENT]
    assert len(unkeyed) == 1 and unkeyed[0]["data"]["server"] == "console"
    assert not console.audit_trail()["keyed"]
