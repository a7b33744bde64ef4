"""Attacks on the audit log: bytes, forged tails, re-hashed chains, keys, two writers."""

from __future__ import annotations

import fcntl
import hashlib
import json
import multiprocessing
import threading
from pathlib import Path

import pytest

from hammr.audit import KEY_ENV, AuditLog, head_path, verify
from hammr.errors import BackendError, InvalidInputError

KEY = "a key of at least sixteen bytes"


@pytest.fixture(autouse=True)
def _no_key_in_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)


def _log(path: Path, key: str | None = None, n: int = 4) -> AuditLog:
    log = AuditLog(path, key=key)
    for i in range(n):
        log.record("note", i=i, text=f"record {i}")
    return log


def _rehash(rec: dict) -> dict:
    body = {k: v for k, v in rec.items() if k not in ("hash", "mac")}
    blob = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    rec["hash"] = hashlib.sha256(blob.encode()).hexdigest()
    return rec


def _canonical(rec: dict) -> bytes:
    return json.dumps(rec, sort_keys=True, separators=(",", ":"), ensure_ascii=False).encode()


def _lines(path: Path) -> list[bytes]:
    return path.read_bytes().split(b"\n")[:-1]


def _put(path: Path, lines: list[bytes]) -> None:
    path.write_bytes(b"".join(line + b"\n" for line in lines))


# ============================================================== every line as bytes
def test_invalid_utf8_is_a_bad_record_not_an_exception(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    lines = _lines(log.path)
    lines[1] = lines[1].replace(b"record 1", b"record \xff")
    _put(log.path, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 2 and "UTF-8" in (report.problem or "")


def test_a_duplicated_key_is_a_bad_record(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    lines = _lines(log.path)
    lines[2] = lines[2].replace(b'"event":"note"', b'"event":"note","event":"note"')
    _put(log.path, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 3 and "twice" in (report.problem or "")


def test_non_canonical_json_is_a_bad_record(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    lines = _lines(log.path)
    lines[0] = json.dumps(json.loads(lines[0]), indent=None).encode()  # ", " and ": "
    _put(log.path, lines)
    report = verify(log.path)
    assert not report.ok and report.first_bad == 1 and "canonical" in (report.problem or "")


def test_a_line_cut_in_the_middle_is_reported(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    log.path.write_bytes(log.path.read_bytes()[:-10])
    report = verify(log.path)
    assert not report.ok and report.first_bad == 4


# ================================================================ the head kept
def test_a_cut_tail_is_caught_without_the_callers_help(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    _put(log.path, _lines(log.path)[:-2])
    report = verify(log.path)
    assert not report.ok and "deleted from the end" in (report.problem or "")


def test_a_forged_record_appended_and_rehashed_is_caught(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    lines = _lines(log.path)
    last = json.loads(lines[-1])
    forged = _rehash(
        {
            "seq": last["seq"] + 1,
            "time": last["time"],
            "event": "decision",
            "data": {"kind": "approve"},
            "prev": last["hash"],
        }
    )
    _put(log.path, [*lines, _canonical(forged)])
    report = verify(log.path)
    assert not report.ok and report.records == 5 and "head file" in (report.problem or "")


def test_a_deleted_head_file_is_reported(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    head_path(log.path).unlink()
    report = verify(log.path)
    assert not report.ok and "missing" in (report.problem or "")


def test_with_a_key_a_rehashed_chain_and_head_are_caught(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl", key=KEY)
    assert verify(log.path, key=KEY).ok
    assert not verify(log.path).ok  # a keyed log needs its key
    # rewrite the whole chain, unkeyed, with a matching head file: only the key tells
    recs = [json.loads(line) for line in _lines(log.path)]
    prev = "0" * 64
    out = []
    for rec in recs:
        rec.pop("mac")
        rec["prev"] = prev
        rec["data"]["text"] = "rewritten"
        prev = _rehash(rec)["hash"]
        out.append(_canonical(rec))
    _put(log.path, out)
    head_path(log.path).write_text(json.dumps({"records": 4, "head": prev, "mac": None}))
    assert verify(log.path).ok  # without the key nobody can tell...
    report = verify(log.path, key=KEY)  # ...with it, the forgery shows
    assert not report.ok and "no HMAC" in (report.problem or "")


def test_a_wrong_key_fails_and_the_key_can_come_from_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(KEY_ENV, KEY)
    log = _log(tmp_path / "a.jsonl")
    assert log.keyed and verify(log.path).ok
    report = verify(log.path, key="another key, sixteen bytes+")
    assert not report.ok and "HMAC" in (report.problem or "")
    with pytest.raises(InvalidInputError, match="16 bytes"):
        AuditLog(tmp_path / "b.jsonl", key="short")


# ================================================================== two writers
def test_two_writers_in_one_process_do_not_interleave(tmp_path: Path) -> None:
    path = tmp_path / "a.jsonl"
    first, second = AuditLog(path), AuditLog(path)

    def write(log: AuditLog, who: str) -> None:
        for i in range(30):
            log.record("note", who=who, i=i)

    threads = [
        threading.Thread(target=write, args=(first, "a")),
        threading.Thread(target=write, args=(second, "b")),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    report = verify(path)
    assert report.ok, report.problem
    assert report.records == 60


def _writer(path: str, who: str) -> None:
    log = AuditLog(path)
    for i in range(25):
        log.record("note", who=who, i=i)


def test_two_writer_processes_do_not_interleave(tmp_path: Path) -> None:
    path = tmp_path / "a.jsonl"
    AuditLog(path).record("note", who="parent")
    ctx = multiprocessing.get_context("fork")
    procs = [ctx.Process(target=_writer, args=(str(path), w)) for w in ("a", "b")]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
    assert all(p.exitcode == 0 for p in procs)
    report = verify(path)
    assert report.ok, report.problem
    assert report.records == 51


def test_a_held_lock_gives_a_clear_error(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl", n=1)
    waiting = AuditLog(log.path, lock_timeout=0)
    with log.path.open("ab") as holder:
        fcntl.flock(holder.fileno(), fcntl.LOCK_EX)
        before = log.path.read_bytes()
        with pytest.raises(BackendError, match="Another writer"):
            waiting.record("note", text="blocked")
        assert log.path.read_bytes() == before
    waiting.record("note", text="now free")
    assert verify(log.path).records == 2
