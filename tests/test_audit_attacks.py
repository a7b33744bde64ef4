"""Attacks on the audit log: bytes, forged tails, re-hashed chains, keys, two writers."""

from __future__ import annotations

import fcntl
import hashlib
import json
import multiprocessing
import os
import threading
from pathlib import Path

import pytest

from hammr.audit import KEY_ENV, AuditLog, anchor_path, head_path, verify
from hammr.errors import AuditLogError, BackendError, InvalidInputError
from hammr.installation import installation_key

KEY = "a key of at least sixteen bytes"


@pytest.fixture(autouse=True)
def _no_key_in_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)


def _log(
    path: Path, key: str | bytes | None = None, n: int = 4, *, anchored: bool = True
) -> AuditLog:
    log = AuditLog(path, key=key, anchored=anchored)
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


HOSTILE_VALUES: dict[str, bytes] = {
    "nested too deep": b"[" * 100_000 + b"]" * 100_000,
    "objects nested too deep": b'{"a":' * 5_000 + b"1" + b"}" * 5_000,
    "a number too large for a float": b"1e999",
    "NaN": b"NaN",
    "-Infinity": b"-Infinity",
    "a lone surrogate": b'"\\ud800"',
}


@pytest.mark.parametrize("value", list(HOSTILE_VALUES))
def test_a_line_json_cannot_hold_faithfully_is_reported_never_raised(
    tmp_path: Path, value: str
) -> None:
    """Every line is read with the same strict reader as the evaluation journal's."""
    log = _log(tmp_path / "a.jsonl")
    lines = _lines(log.path)
    lines[1] = lines[1].replace(b'"i":1', b'"i":' + HOSTILE_VALUES[value])
    _put(log.path, lines)
    report = verify(log.path, anchor=False)
    assert not report.ok and report.first_bad == 2 and report.records == 4
    with pytest.raises(InvalidInputError, match="fails verification"):
        AuditLog(log.path)


@pytest.mark.parametrize("where", ["value", "key"])
def test_text_that_is_not_unicode_is_refused_before_anything_is_written(
    tmp_path: Path, where: str
) -> None:
    log = _log(tmp_path / "a.jsonl")
    before = log.path.read_bytes()
    data = {"text": "\ud800"} if where == "value" else {"nested": {"\udfff": 1}}
    with pytest.raises(InvalidInputError, match="surrogate"):
        log.record("note", **data)
    assert log.path.read_bytes() == before and len(log) == 4
    assert verify(log.path).ok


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
    assert verify(log.path, anchor=False).ok  # without the key or the anchor nobody can tell...
    report = verify(log.path, key=KEY, anchor=False)  # ...with the key, the forgery shows
    assert not report.ok and "no HMAC" in (report.problem or "")
    report = verify(log.path)  # ...and the anchor in the state folder shows it without the key
    assert not report.ok and "rewritten" in (report.problem or "")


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


def test_data_nested_deeper_than_a_line_may_be_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    from hammr.chain import MAX_DEPTH

    log = _log(tmp_path / "a.jsonl")
    before = log.path.read_bytes()

    def nested(depth: int) -> list:
        value: list = []
        for _ in range(depth - 1):
            value = [value]
        return value

    with pytest.raises(InvalidInputError, match="nested deeper"):
        log.record("note", value=nested(2000))
    with pytest.raises(InvalidInputError, match="nested deeper"):
        log.record("note", value=nested(MAX_DEPTH - 1))  # the record and its data hold two
    assert log.path.read_bytes() == before and len(log) == 4
    log.record("note", value=nested(MAX_DEPTH - 2))  # as deep as a line may be: it verifies
    assert verify(log.path).ok


# ============================================== the anchor kept in the state folder
def _fifteen(path: Path, key: str | None) -> tuple[AuditLog, bytes, bytes]:
    """A log of 15 records (a plan, a rejection, an approval, actions) and its first 10
    records' bytes with the head file as it was at record 10."""
    log = AuditLog(path, key=key)
    log.record("plan", digest="a" * 64)
    log.record("decision", kind="reject", reason="too close to the bin")
    for i in range(8):
        log.record("note", i=i)
    saved, saved_head = path.read_bytes(), head_path(path).read_bytes()
    log.record("decision", kind="approve")
    for i in range(4):
        log.record("action", index=i + 1, ok=True)
    assert len(log) == 15
    return log, saved, saved_head


@pytest.mark.parametrize("key", [None, KEY], ids=["unkeyed", "keyed"])
def test_a_rollback_with_the_head_file_put_back_is_caught(tmp_path: Path, key: str | None) -> None:
    log, saved, saved_head = _fifteen(tmp_path / "a.jsonl", key)
    anchor = anchor_path(log.path)
    log.path.write_bytes(saved)
    head_path(log.path).write_bytes(saved_head)
    assert verify(log.path, key=key, anchor=False).ok  # the log and its head agree...
    report = verify(log.path, key=key)  # ...but the anchor in the state folder does not
    assert not report.ok and report.records == 10
    assert "rolled back" in (report.problem or "")
    assert "15 records" in (report.problem or "") and log.head in (report.problem or "")
    assert str(anchor.parent) in (report.problem or "")
    before = log.path.read_bytes()
    with pytest.raises(InvalidInputError, match="rolled back") as refused:
        AuditLog(log.path, key=key)
    assert anchor.name in str(refused.value)
    with pytest.raises(InvalidInputError, match="rolled back"):
        log.record("note", text="after the rollback")  # a writer already open refuses too
    assert log.path.read_bytes() == before


def test_a_forged_unkeyed_tail_with_a_rewritten_head_is_caught(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    lines = _lines(log.path)
    last = json.loads(lines[-1])
    forged = _rehash(
        {
            "seq": 5,
            "time": last["time"],
            "event": "decision",
            "data": {"kind": "approve", "who": "mallory"},
            "prev": last["hash"],
        }
    )
    _put(log.path, [*lines, _canonical(forged)])
    head_path(log.path).write_text(json.dumps({"records": 5, "head": forged["hash"], "mac": None}))
    assert verify(log.path, anchor=False).ok  # chain and head agree: only the anchor tells
    report = verify(log.path)
    assert not report.ok and "anchor" in (report.problem or "")
    with pytest.raises(InvalidInputError, match="anchor"):
        AuditLog(log.path)


def test_a_whole_unkeyed_log_replaced_is_caught(tmp_path: Path) -> None:
    path = tmp_path / "a.jsonl"
    _log(path, n=6)
    other = tmp_path / "elsewhere"
    other.mkdir()
    _log(other / "a.jsonl", n=6)  # a consistent log of its own, written elsewhere
    path.write_bytes((other / "a.jsonl").read_bytes())
    head_path(path).write_bytes(head_path(other / "a.jsonl").read_bytes())
    report = verify(path)
    assert not report.ok and "rewritten" in (report.problem or "")


def test_a_keyed_log_rewritten_unkeyed_is_caught_without_the_key(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl", key=KEY)
    recs = [json.loads(line) for line in _lines(log.path)]
    prev, out = "0" * 64, []
    for rec in recs:
        rec.pop("mac")
        rec["prev"] = prev
        prev = _rehash(rec)["hash"]
        out.append(_canonical(rec))
    _put(log.path, out)
    head_path(log.path).write_text(json.dumps({"records": 4, "head": prev, "mac": None}))
    report = verify(log.path)  # no key given: the anchor still says the log is keyed
    assert not report.ok and "keyed" in (report.problem or "")


@pytest.mark.parametrize("recreate", [None, b""], ids=["deleted", "emptied"])
def test_a_log_deleted_whole_is_refused_and_nothing_is_created(
    tmp_path: Path, recreate: bytes | None
) -> None:
    log = _log(tmp_path / "a.jsonl", n=5)
    log.path.unlink()
    head_path(log.path).unlink()
    if recreate is not None:
        log.path.write_bytes(recreate)
    with pytest.raises(InvalidInputError, match="anchor") as refused:
        AuditLog(log.path)
    assert anchor_path(log.path).name in str(refused.value)
    assert "5 records" in str(refused.value)
    assert log.path.exists() == (recreate is not None)
    assert not head_path(log.path).exists()
    if recreate is None:
        with pytest.raises(InvalidInputError, match="anchor"):
            verify(log.path)
    else:
        assert "rolled back" in (verify(log.path).problem or "")


def test_a_refused_open_leaves_no_empty_log_behind(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl")
    log.path.unlink()  # the head file stays: the log was deleted, not never written
    with pytest.raises(InvalidInputError, match=r"a\.jsonl\.head"):
        AuditLog(log.path, anchored=False).record("note", text="into a new file")
    assert not log.path.exists()


def test_the_first_open_anchors_an_existing_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = _log(tmp_path / "a.jsonl", n=6, anchored=False)
    assert not anchor_path(log.path).exists()
    assert verify(log.path).anchor is None  # no anchor: checked against the head file only
    saved, saved_head = log.path.read_bytes(), head_path(log.path).read_bytes()
    AuditLog(log.path).record("note", text="seventh")  # the first open anchors it
    assert anchor_path(log.path).exists()
    report = verify(log.path)
    assert report.ok and report.anchor == str(anchor_path(log.path)) and report.records == 7
    log.path.write_bytes(saved)
    head_path(log.path).write_bytes(saved_head)
    assert "rolled back" in (verify(log.path).problem or "")


def test_a_copy_elsewhere_is_verified_against_the_original_anchor(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl", n=6)
    copy = tmp_path / "copy"
    copy.mkdir()
    moved = copy / "a.jsonl"
    moved.write_bytes(log.path.read_bytes())
    head_path(moved).write_bytes(head_path(log.path).read_bytes())
    assert verify(moved).anchor is None  # the anchor is by path: the copy has none
    report = verify(moved, anchor=anchor_path(log.path))
    assert report.ok and report.anchor == str(anchor_path(log.path))
    _put(moved, _lines(moved)[:-2])
    head = json.loads(_lines(moved)[-1])["hash"]
    head_path(moved).write_text(json.dumps({"records": 4, "head": head, "mac": None}))
    assert "rolled back" in (verify(moved, anchor=anchor_path(log.path)).problem or "")
    with pytest.raises(InvalidInputError, match="no anchor"):
        verify(moved, anchor=copy / "missing.anchor")


@pytest.mark.parametrize(
    "forge",
    [
        lambda t: t.replace('"records":4', '"records":4,"records":4'),
        lambda t: t.replace('"records":4', '"records":4.0'),
        lambda t: t.replace('"keyed":false', '"keyed":0'),
        lambda t: t.replace('"version":1', '"version":1,"extra":1'),
    ],
    ids=["a key twice", "a float count", "an int for a bool", "an unknown field"],
)
def test_an_anchor_not_as_its_writer_writes_one_is_refused(tmp_path: Path, forge) -> None:
    log = _log(tmp_path / "a.jsonl")
    where = anchor_path(log.path)
    where.write_text(forge(where.read_text()))
    report = verify(log.path)
    assert not report.ok and "malformed" in (report.problem or "")
    with pytest.raises(InvalidInputError, match="malformed"):
        AuditLog(log.path)


def test_the_anchor_and_its_folder_are_private(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.jsonl", key=KEY)
    where = anchor_path(log.path)
    assert where.stat().st_mode & 0o777 == 0o600
    assert where.parent.stat().st_mode & 0o777 == 0o700
    assert [p.name for p in where.parent.iterdir()] == [where.name]  # no temporary left


def test_the_anchor_follows_two_writers(tmp_path: Path) -> None:
    path = tmp_path / "a.jsonl"
    first, second = AuditLog(path, key=KEY), AuditLog(path, key=KEY)
    for i in range(5):
        first.record("note", who="a", i=i)
        second.record("note", who="b", i=i)
    report = verify(path, key=KEY)
    assert report.ok and report.records == 10 and report.keyed
    assert report.anchor == str(anchor_path(path))
    anchor = json.loads(anchor_path(path).read_text())
    assert anchor["records"] == 10 and anchor["head"] == second.head and anchor["keyed"]


def test_a_keyed_log_verifies_with_the_installation_key_by_default(tmp_path: Path) -> None:
    key = installation_key()
    log = _log(tmp_path / "a.jsonl", key=key)
    report = verify(log.path)  # no key given, none in the environment: the installation's
    assert report.ok and report.keyed and report.records == 4


@pytest.mark.parametrize("keep", [0, 1, 7, 14])
def test_a_rollback_to_any_earlier_record_with_a_consistent_head_is_caught(
    tmp_path: Path, keep: int
) -> None:
    log = _log(tmp_path / "a.jsonl", n=15)
    lines = _lines(log.path)[:keep]
    _put(log.path, lines)
    head = json.loads(lines[-1])["hash"] if lines else "0" * 64
    head_path(log.path).write_text(json.dumps({"records": keep, "head": head, "mac": None}))
    assert verify(log.path, anchor=False).ok
    report = verify(log.path)
    assert not report.ok and "rolled back" in (report.problem or "")
    with pytest.raises(InvalidInputError, match="rolled back"):
        AuditLog(log.path)


# ============================================================ files that are not what they seem
def _finishes(call, fifo: Path | None = None):  # type: ignore[no-untyped-def]
    """What ``call()`` returns or raises, or ``"blocked"`` when it is still waiting after a
    generous 30 s (then ``fifo``'s other end is opened, so that the call ends at last)."""
    out: list[object] = []

    def target() -> None:
        try:
            out.append(call())
        except BaseException as exc:  # handed to the test
            out.append(exc)

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(30)
    if thread.is_alive():
        if fifo is not None:
            os.close(os.open(fifo, os.O_RDWR | os.O_NONBLOCK))
        thread.join(30)
        return "blocked"
    return out[0]


def _head_a_fifo(log: AuditLog) -> Path:
    head = head_path(log.path)
    head.unlink()
    os.mkfifo(head)
    return head


def _log_a_fifo(log: AuditLog) -> Path:
    log.path.unlink()
    os.mkfifo(log.path)
    return log.path


def _log_a_directory(log: AuditLog) -> Path:
    log.path.unlink()
    log.path.mkdir()
    return log.path


def _head_a_directory(log: AuditLog) -> Path:
    head = head_path(log.path)
    head.unlink()
    head.mkdir()
    return head


def _log_a_link_to_itself(log: AuditLog) -> Path:
    log.path.unlink()
    log.path.symlink_to(log.path)
    return log.path


def _head_a_link_to_a_fifo(log: AuditLog) -> Path:
    fifo = log.path.parent / "elsewhere" / "pipe"
    fifo.parent.mkdir()
    os.mkfifo(fifo)
    head = head_path(log.path)
    head.unlink()
    head.symlink_to(fifo)
    return fifo


def _anchor_a_fifo(log: AuditLog) -> Path:
    where = anchor_path(log.path)
    where.unlink()
    os.mkfifo(where)
    return where


TRICKS = [
    _head_a_fifo,
    _log_a_fifo,
    _log_a_directory,
    _head_a_directory,
    _log_a_link_to_itself,
    _head_a_link_to_a_fifo,
    _anchor_a_fifo,
]


@pytest.mark.parametrize("trick", TRICKS, ids=lambda t: t.__name__.strip("_"))
@pytest.mark.parametrize("call", ["verify", "open", "record"])
def test_a_file_put_in_a_logs_place_is_refused_without_blocking(
    tmp_path: Path, trick, call: str
) -> None:
    log = _log(tmp_path / "a.jsonl")
    fifo = trick(log)
    if call == "verify":
        got = _finishes(lambda: verify(log.path), fifo)
    elif call == "open":
        got = _finishes(lambda: AuditLog(log.path), fifo)
    else:
        got = _finishes(lambda: log.record("after"), fifo)
    assert got != "blocked", f"{call} blocked on {fifo.name}"
    if call == "verify" and not isinstance(got, BaseException):
        assert not got.ok and got.problem  # type: ignore[attr-defined]
        return
    assert isinstance(got, AuditLogError), repr(got)
    assert isinstance(got, InvalidInputError)  # as every refusal of a log was
    assert (
        str(log.path) in str(got) or head_path(log.path).name in str(got) or fifo.name in str(got)
    )
    if fifo == log.path:
        assert "not a regular file" in str(got) or "cannot be opened" in str(got)


def _cut_leaving_the_head(log: AuditLog) -> None:
    _put(log.path, _lines(log.path)[:10])


def _cut_and_rewrite_the_head(log: AuditLog) -> None:
    """A cut that leaves a consistent log: its head file rewritten to match (unanchored)."""
    lines = _lines(log.path)[:10]
    _put(log.path, lines)
    last = json.loads(lines[-1])
    head_path(log.path).write_text(
        json.dumps({"records": 10, "head": last["hash"], "mac": None}, separators=(",", ":")) + "\n"
    )


def _junk_appended(log: AuditLog) -> None:
    with log.path.open("ab") as f:
        f.write(b'{"not":"a record"}\n')


def _last_record_replaced_by_another_of_one_length(log: AuditLog) -> None:
    lines = _lines(log.path)
    rec = json.loads(lines[-1])
    rec["data"]["text"] = rec["data"]["text"][::-1]  # same length, rehashed
    _put(log.path, [*lines[:-1], _canonical(_rehash(rec))])


def _a_record_edited_in_place(log: AuditLog) -> None:
    """One earlier record's text changed in place: the log's length and last line kept."""
    import time

    written = log.path.stat().st_ctime_ns
    edited = log.path.read_bytes().replace(b"record 3", b"record X")
    deadline = time.monotonic() + 30
    while True:  # wait for the clock to tick past the writer's last write (an event)
        with log.path.open("r+b") as f:
            f.write(edited)
        if log.path.stat().st_ctime_ns != written or time.monotonic() > deadline:
            return
        time.sleep(0.01)


@pytest.mark.parametrize(
    "cut",
    [
        _a_record_edited_in_place,
        _cut_leaving_the_head,
        _cut_and_rewrite_the_head,
        _junk_appended,
        _last_record_replaced_by_another_of_one_length,
    ],
    ids=lambda c: c.__name__.strip("_"),
)
@pytest.mark.parametrize("anchored", [True, False], ids=["anchored", "unanchored"])
def test_an_open_writer_never_appends_onto_a_log_changed_under_it(
    tmp_path: Path, cut, anchored: bool
) -> None:
    log = _log(tmp_path / "a.jsonl", n=15, anchored=anchored)
    cut(log)
    before = log.path.read_bytes()
    with pytest.raises(AuditLogError, match=str(log.path)):
        log.record("stop", who="alice")
    assert log.path.read_bytes() == before  # nothing was appended
    with pytest.raises(AuditLogError):  # and it stays refused
        log.record("stop", who="alice")
    assert log.path.read_bytes() == before
    assert len(log) == 15


def test_another_writers_records_are_still_taken_up(tmp_path: Path) -> None:
    first = _log(tmp_path / "a.jsonl", n=3)
    second = AuditLog(first.path)
    second.record("other", n=1)
    first.record("mine", n=2)
    assert len(first) == 5 and verify(first.path).ok
