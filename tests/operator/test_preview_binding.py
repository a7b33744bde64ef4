"""An approval is bound to the preview its approver saw: the operator's socket answers a preview
with its grounded digest and approves only the grounded plan named; a client's later preview
(in a scene changed meanwhile) cannot take the operator's approval over."""

from __future__ import annotations

from pathlib import Path

import pytest

from hammr.audit import AuditLog
from hammr.errors import ApprovalError
from hammr.operator import Operator
from hammr.operator.channel import OperatorChannel, ask, main
from hammr.sim import MujocoBackend


@pytest.fixture
def served(tmp_path: Path):
    op = Operator(MujocoBackend(width=160, height=120), audit=AuditLog(tmp_path / "audit.jsonl"))
    op.load_task("client", "reach_target", seed=0, variation=0)
    digest = op.propose("client", "reach the red target").plan.digest
    path = tmp_path / "op.sock"
    channel = OperatorChannel(op, path)
    try:
        yield op, path, digest
    finally:
        channel.close()
        op.close()


def test_a_clients_later_preview_cannot_take_the_operators_approval(served) -> None:
    op, path, digest = served
    seen = ask(path, "preview", digest, operator="alice")
    assert seen["ok"] and seen["grounded_digest"] in seen["text"]
    op.load_task("client", "reach_target", seed=7, variation=0)  # the client changes the scene
    theirs = op.preview(digest)  # and previews the plan itself
    assert theirs.digest != seen["grounded_digest"]
    for args in ((digest, seen["grounded_digest"]), (digest,)):
        refused = ask(path, "approve", *args, operator="alice")
        assert not refused["ok"] and "preview" in refused["error"]
        assert theirs.digest not in refused["error"]  # nobody is told what to approve unseen
        assert op.plans.get(digest).status == "awaiting_approval"
    again = ask(path, "preview", digest, operator="alice")  # the operator looks again
    assert again["grounded_digest"] == theirs.digest
    assert ask(path, "approve", digest, again["grounded_digest"], operator="alice")["ok"]
    assert op.plans.get(digest).status == "approved"


def test_the_command_line_approves_the_preview_it_showed(served, capsys) -> None:
    op, path, digest = served
    socket = ["--socket", str(path), "--operator", "alice"]
    assert main([*socket, "preview", digest]) == 0
    shown = capsys.readouterr().out
    op.load_task("client", "reach_target", seed=7, variation=0)
    op.preview(digest)  # a client's preview in another scene
    assert main([*socket, "approve", digest]) == 1
    assert "preview it again" in capsys.readouterr().err
    assert main([*socket, "preview", digest]) == 0
    assert capsys.readouterr().out != shown
    assert main([*socket, "approve", digest]) == 0
    assert "Approved" in capsys.readouterr().out
    assert op.plans.get(digest).status == "approved"


def test_the_core_approves_only_the_preview_named(served) -> None:
    op, _, digest = served
    with pytest.raises(ApprovalError, match="no preview"):
        op.approve(digest, "alice", grounded_digest="0" * 64)
    first = op.preview(digest)
    with pytest.raises(ApprovalError, match="was previewed"):
        op.approve(digest, "alice")
    op.load_task("client", "reach_target", seed=7, variation=0)
    op.preview(digest)
    with pytest.raises(ApprovalError, match="previewed again"):
        op.approve(digest, "alice", grounded_digest=first.digest)
    assert op.plans.get(digest).status == "awaiting_approval"
