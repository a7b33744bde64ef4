"""The MCP server's audit log: keyed and in the state folder by default, shown by a tool."""

from __future__ import annotations

import asyncio
from pathlib import Path

import operator_stub
import pytest

from hammr.audit import KEY_ENV, verify
from hammr.installation import installation_key, state_dir
from hammr.mcp.cli import _parser, audit_log
from hammr.mcp.observations import ObservationStore
from hammr.mcp.server import build_server
from hammr.operator import Operator


@pytest.fixture(autouse=True)
def _no_key_in_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)


def test_the_servers_log_is_keyed_and_in_the_state_folder_by_default() -> None:
    args = _parser().parse_args([])
    log, choice = audit_log(args.audit, unkeyed=args.audit_unkeyed)
    log.record("note", text="first")
    assert log.keyed and choice.key == installation_key()
    assert log.path.parent == state_dir() / "audit"
    assert verify(log.path, key=installation_key()).ok


def test_audit_unkeyed_is_an_option() -> None:
    args = _parser().parse_args(["--audit-unkeyed"])
    log, choice = audit_log(args.audit, unkeyed=args.audit_unkeyed)
    assert args.audit_unkeyed and not log.keyed and choice.key is None


def test_the_audit_status_tool_shows_path_count_head_key_and_anchor(tmp_path: Path) -> None:
    log, _ = audit_log(str(tmp_path / "audit.jsonl"))
    operator = Operator(operator_stub.robot(), audit=log)
    server = build_server(operator, ObservationStore(tmp_path / "obs"))
    try:
        operator.stop("someone")  # a record
        status = asyncio.run(server.call_tool("audit_status", {})).structured_content
    finally:
        operator.close()
    assert status["path"] == str(log.path) and status["keyed"] and status["anchored"]
    assert status["anchor"] == str(log.anchor_path) and status["verified"]
    assert status["records"] >= 1 and len(status["head"]) == 64
