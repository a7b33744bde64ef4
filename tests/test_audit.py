"""The hash-chained audit log (hammr.audit)."""

from __future__ import annotations

import enum
import hashlib
import json
from pathlib import Path

import pytest

from hammr.audit import GENESIS, AuditLog, verify
from hammr.errors import InvalidInputError
from hammr.planner import Planner


class Colour(enum.Enum):
    RED = "red"


@pytest.fixture
def log(tmp_path: Path) -> AuditLog:
    log = AuditLog(tmp_path / "audit.jsonl")
    plan = Planner().plan("push the maroon button")
    log.record("plan", plan=plan, digest=plan.digest)
    log.record("edit", text="lower the approach height by 2 cm", changes=("a", "b"))
    log.record("decision", kind="approve", approver="ann", colour=Colour.RED)
    log.record("motion.step", index=1, ok=True, error_m=0.0004)
    log.record("motion.done", success=True)
    return log


def _lines(log: AuditLog) -> list[str]:
    return log.path.read_text(encoding="utf-8").splitlines()


def _write(log: AuditLog, lines: list[str]) -> None:
    log.path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def test_records_chain_by_hash(log: AuditLog) -> None:
    records = [json.loads(line) for line in _lines(log)]
    assert [r["seq"] for r in records] == [1, 2, 3, 4, 5]
    assert records[0]["prev"] == GENESIS
    for i in range(1, len(records)):
        assert records[i]["prev"] == records[i - 1]["hash"]
    assert records[-1]["hash"] == log.head and len(log) == 5
    assert records[0]["data"]["plan"]["task"] == "push_button"
    assert records[2]["data"]["colour"] == "red"
    report = verify(log.path, head=log.head)
    assert report.ok and report.records == 5 and report.first_bad is None and bool(report)


def test_verify_catches_a_changed_record(log: AuditLog) -> None:
    lines = _lines(log)
    lines[2] = lines[2].replace('"approver":"ann"', '"approver":"mallory"')
    _write(log, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 3 and "changed" in (report.problem or "")


def test_verify_catches_a_changed_and_rehashed_record(log: AuditLog) -> None:
    lines = _lines(log)
    rec = json.loads(lines[1])
    rec["data"]["text"] = "something else"
    body = {k: v for k, v in rec.items() if k != "hash"}
    canonical = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    rec["hash"] = hashlib.sha256(canonical.encode()).hexdigest()
    lines[1] = json.dumps(rec, sort_keys=True, separators=(",", ":"))
    _write(log, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 2 and "re-hashed" in (report.problem or "")


def test_verify_catches_a_deleted_record(log: AuditLog) -> None:
    lines = _lines(log)
    del lines[1]
    _write(log, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 2
    assert "record 2 was deleted" in (report.problem or "")


def test_verify_catches_swapped_records(log: AuditLog) -> None:
    lines = _lines(log)
    lines[1], lines[3] = lines[3], lines[1]
    _write(log, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 2 and "reordered" in (report.problem or "")


def test_verify_catches_a_truncated_tail(log: AuditLog) -> None:
    _write(log, _lines(log)[:-1])
    report = verify(log.path)  # the head kept beside the log says 5 records
    assert not report.ok and report.records == 4 and report.first_bad == 5
    assert "deleted from the end" in (report.problem or "")


def test_verify_catches_garbage(log: AuditLog) -> None:
    lines = _lines(log)
    lines.insert(2, "not json")
    _write(log, lines)
    assert verify(log.path).first_bad == 3


def test_reopening_appends_to_the_chain(log: AuditLog) -> None:
    again = AuditLog(log.path)
    assert len(again) == 5 and again.head == log.head
    again.record("note", text="appended later")
    assert verify(log.path).records == 6 and verify(log.path).ok


def test_a_broken_log_is_not_appended_to(log: AuditLog) -> None:
    lines = _lines(log)
    del lines[0]
    _write(log, lines)
    with pytest.raises(InvalidInputError, match="fails verification"):
        AuditLog(log.path)


@pytest.mark.parametrize(
    ("event", "data"),
    [
        ("Plan", {}),
        ("", {}),
        ("plan step", {}),
        ("plan", {"x": float("nan")}),
        ("plan", {"x": object()}),
        ("plan", {"x": {1: "a"}}),
    ],
)
def test_bad_records_write_nothing(log: AuditLog, event: str, data: dict[str, object]) -> None:
    before = log.path.read_bytes()
    with pytest.raises(InvalidInputError):
        log.record(event, **data)
    assert log.path.read_bytes() == before and len(log) == 5


def test_missing_paths(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="does not exist"):
        AuditLog(tmp_path / "nowhere" / "audit.jsonl")
    with pytest.raises(InvalidInputError, match="no audit log"):
        verify(tmp_path / "missing.jsonl")
