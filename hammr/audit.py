"""An append-only, hash-chained JSONL audit log whose every byte is checked.

One JSON object per line, in canonical form (sorted keys, no spaces, UTF-8)::

    {"data":{...},"event":"plan","hash":"<SHA-256 of this record>","prev":"<hash of record
     seq-1, or 64 zeros>","seq":1,"time":"2026-...Z"}

``hash`` is the SHA-256 hex of the canonical JSON of the record without ``hash`` and ``mac``.
With a key (``key=`` or the environment variable :data:`KEY_ENV`), every record also carries
``mac``, the HMAC-SHA256 of its ``hash`` under the key: only the key's holder can extend or
rewrite the chain so that it verifies.

Beside the log, ``<log>.head`` holds the number of records and the last hash (and its HMAC when
keyed), rewritten atomically after every append. :func:`verify` reads every line as bytes and
reports, never raises on, the first bad record: invalid UTF-8, duplicate keys, non-canonical
JSON, a changed, deleted, reordered or re-hashed record, and a tail cut off or forged (the
chain no longer ends at the head kept beside it, or at the ``head`` a caller kept).

The head file lives where the log lives; a copy of it, the anchor, is kept in the installation's
state folder (:mod:`hammr.audit_anchor`), out of reach of whoever can write the log's folder.
The mechanics (the canonical form, hashing, HMAC, strict reading of a line, replacing a small
file atomically, the anchor file) are those the evaluation journal uses too: :mod:`hammr.chain`
and :mod:`hammr.anchor`.
:class:`AuditLog` writes it after every append and refuses a log that is shorter than its
anchor or differs from it (a rollback with an old head file put back, a forged tail with a
rewritten head, a log replaced or deleted whole); :func:`verify` checks it when there is one.

Writers take an exclusive lock on the log file (``fcntl.flock``) for each append and pick up
records another writer appended meanwhile, so two writers, in one process or two, never
interleave: the second waits, up to ``lock_timeout`` seconds, then gets a clear error.
:func:`verify` reads under a shared lock, so it never sees a record without its head.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import fcntl
import math
import os
import re
import threading
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from pydantic import BaseModel

from hammr.anchor import AUDIT, Anchor
from hammr.audit_anchor import anchor_path, compare, write_anchor
from hammr.chain import (
    COMPACT_UTF8,
    GENESIS,
    MAX_DEPTH,
    load_file,
    loads_strict,
    log_key,
    mac,
    mac_matches,
    replace_file,
    seal,
)
from hammr.errors import AuditLogError, BackendError, InvalidInputError
from hammr.installation import installation_key
from hammr.regular_file import NotRegularFile, open_regular
from hammr.shutdown import deferred

__all__ = [
    "GENESIS",
    "KEY_ENV",
    "AuditLog",
    "AuditReport",
    "anchor_path",
    "head_path",
    "verify",
    "verify_audit_log",
]

KEY_ENV = "HAMMR_AUDIT_KEY"
"""Environment variable holding the HMAC key (text) when none is passed."""

_EVENT = re.compile(r"^[a-z][a-z0-9_.]{0,63}$")
_KEYS = {"seq", "time", "event", "data", "prev", "hash"}
_HEX64 = re.compile(r"^[0-9a-f]{64}$")


def head_path(path: str | os.PathLike[str]) -> Path:
    """Where the head of the log at ``path`` is kept: ``<path>.head``."""
    file = Path(path)
    return file.with_name(file.name + ".head")


_FORM = COMPACT_UTF8
"""Every record's form: sorted keys, no spaces, UTF-8 (:mod:`hammr.chain`)."""


def _key(key: bytes | str | None) -> bytes | None:
    return log_key(key, env=KEY_ENV, what="An audit key")


def _head_text(records: int, head: str) -> str:
    """What the head file's HMAC covers."""
    return f"{records}:{head}"


def _unicode(text: str, where: str) -> str:
    """``text``, refused when UTF-8 cannot hold it (a lone surrogate)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise InvalidInputError(
            f"{where} holds a lone surrogate ({text[:40]!r}), which is not text UTF-8 can "
            "hold; pass valid Unicode text."
        ) from None
    return text


def _plain(value: Any, where: str, depth: int = 2) -> Any:
    """``value`` as JSON data (models, enums, dataclasses, datetimes and tuples converted).

    ``depth``: how deeply ``value`` stands in its record (the record is 1, its ``data`` 2); a
    list or dict deeper than :data:`hammr.chain.MAX_DEPTH` is refused, as reading it would be.
    """
    if isinstance(value, str):
        return _unicode(value, where)
    if value is None or isinstance(value, (bool, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidInputError(f"{where} is {value}; audit records hold finite numbers.")
        return value
    if isinstance(value, BaseModel):
        return _plain(value.model_dump(mode="json"), where, depth)
    if isinstance(value, enum.Enum):
        return _plain(value.value, where, depth)
    if isinstance(value, (_dt.datetime, _dt.date)):
        return value.isoformat()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _plain(dataclasses.asdict(value), where, depth)
    if isinstance(value, (Mapping, list, tuple)) and depth > MAX_DEPTH:
        raise InvalidInputError(
            f"{where} is nested deeper than {MAX_DEPTH} levels (the record counted), which an "
            "audit record cannot hold; record a flatter summary."
        )
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise InvalidInputError(f"{where} has a non-text key {key!r}; use str keys.")
            out[_unicode(key, f"a key of {where}")] = _plain(item, f"{where}.{key}", depth + 1)
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(item, f"{where}[{i}]", depth + 1) for i, item in enumerate(value)]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _plain(value.tolist(), where, depth)
    raise InvalidInputError(
        f"{where} is a {type(value).__name__}, which an audit record cannot hold; pass text, "
        "numbers, lists, dicts, enums, datetimes or pydantic models."
    )


@dataclasses.dataclass(frozen=True)
class AuditReport:
    """What :func:`verify` found.

    Attributes:
        ok: the whole chain is intact (and ends at ``head`` when one was given).
        records: how many records were read.
        head: hash of the last intact record (``GENESIS`` for an empty log).
        first_bad: 1-based line number of the first broken record, or ``None``.
        problem: a sentence naming the first record changed, deleted or reordered.
        keyed: whether the log's records carry an HMAC.
        anchor: the anchor file the log was checked against, or ``None`` (none was found, or
            ``anchor=False`` was passed).
    """

    ok: bool
    records: int
    head: str
    first_bad: int | None = None
    problem: str | None = None
    keyed: bool = False
    anchor: str | None = None
    by_anchor: bool = dataclasses.field(default=False, repr=False, compare=False)
    """Whether the problem is the anchor's (the log and its head file agree with each other)."""

    def __bool__(self) -> bool:
        return self.ok


def _parse_line(line: bytes) -> tuple[dict[str, Any] | None, str | None]:
    """A record and ``None``, or ``None`` and what is wrong with the line's bytes."""
    rec, problem = loads_strict(line)
    if problem is not None:
        return None, problem
    if not isinstance(rec, dict):
        return None, "is not a JSON object"
    keys = set(rec)
    if keys != _KEYS and keys != {*_KEYS, "mac"}:
        return None, "was changed (it is not a complete audit record)"
    try:
        canonical = _FORM.encode(rec) == line
    except (ValueError, TypeError, RecursionError):  # a lone surrogate; nesting at the limit
        canonical = False
    if not canonical:
        return None, "is not in canonical JSON form (it was rewritten)"
    return rec, None


def _read_head(file: Path) -> tuple[dict[str, Any] | None, str | None]:
    where = head_path(file)
    if not where.exists():
        return None, f"the head file {where.name} beside the log is missing"
    data, problem = load_file(where)
    if problem is not None:
        return None, f"the head file {where.name} is unreadable"
    ok = (
        isinstance(data, dict)
        and set(data) == {"records", "head", "mac"}
        and type(data["records"]) is int
        and isinstance(data["head"], str)
        and (data["mac"] is None or isinstance(data["mac"], str))
    )
    if not ok:
        return None, f"the head file {where.name} is malformed"
    return data, None


def _anchor_file(file: Path, anchor: str | os.PathLike[str] | bool | None) -> Path | None:
    """The anchor ``verify`` checks ``file`` against (``None``: no anchor is checked)."""
    if anchor is False:
        return None
    if anchor is None or anchor is True:
        where = anchor_path(file)
        return where if where.exists() else None
    if isinstance(anchor, (str, os.PathLike)):
        given = Path(anchor)
        if not given.is_file():
            raise InvalidInputError(
                f"There is no anchor at {given}; pass the anchor_path() of the log's original "
                "place, or anchor=False to check the log and its head file only."
            )
        return given
    raise InvalidInputError("anchor= must be a path, None (the log's own) or False (none).")


def _open_log(file: Path, *, exclusive: bool, create: bool) -> IO[bytes]:
    """``file`` opened, unbuffered, for reading and appending (``exclusive``) or reading only;
    never blocking, and only when it is a regular file (or a link to one)."""
    flags = os.O_RDWR | os.O_APPEND | (os.O_CREAT if create else 0) if exclusive else os.O_RDONLY
    what = "nothing was written" if exclusive else "it was not read"
    try:
        fd = open_regular(file, flags, 0o644, follow=True)
    except NotRegularFile as exc:
        raise AuditLogError(
            f"The audit log {file} is {exc.kind}, not a regular file; {what}. Move it aside and "
            "restore the log from a copy, or open a new log at another path."
        ) from None
    except FileNotFoundError:
        raise AuditLogError(
            f"The audit log {file} disappeared while it was being opened; {what}. Restore "
            "it, or open a new log."
        ) from None
    except OSError as exc:
        raise AuditLogError(
            f"The audit log {file} cannot be opened ({exc.strerror}); {what}. Make it a "
            "readable regular file again, or open a new log at another path."
        ) from None
    return os.fdopen(fd, "r+b" if exclusive else "rb", buffering=0)


def _read_all(f: IO[bytes]) -> bytes:
    """Every byte of the open log ``f``, from its start."""
    f.seek(0)
    return f.read()


@contextmanager
def _locked(
    file: Path, *, exclusive: bool, timeout: float, create: bool = False
) -> Iterator[IO[bytes]]:
    """``file`` opened for appending (``exclusive``) or reading, and locked, waiting up to
    ``timeout`` seconds for another writer. Only ``create`` makes a missing file.

    Raises:
        AuditLogError: the file is no regular file, disappeared or cannot be opened.
        BackendError: another writer held its lock for ``timeout`` seconds.
    """
    f = _open_log(file, exclusive=exclusive, create=create)
    try:
        deadline = time.monotonic() + timeout
        mode = fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH
        while True:
            try:
                fcntl.flock(f.fileno(), mode | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    what = "nothing was written" if exclusive else "it was not read"
                    raise BackendError(
                        f"Another writer has held the audit log {file} for {timeout:g} s; "
                        f"{what}. Close the other writer or give this one its own log."
                    ) from None
                time.sleep(0.01)
        yield f
    finally:
        f.close()  # closing releases the lock


def _keyed_bytes(raw: bytes) -> bool:
    """Whether the first record of a log's bytes carries an HMAC."""
    rec, _ = _parse_line(raw.split(b"\n", 1)[0])
    return rec is not None and "mac" in rec


def verify(
    path: str | os.PathLike[str],
    *,
    head: str | None = None,
    key: bytes | str | None = None,
    anchor: str | os.PathLike[str] | bool | None = None,
    lock_timeout: float = 10.0,
) -> AuditReport:
    """Check an audit log, byte by byte, against its chain, the head kept beside it and its
    anchor in the state folder.

    Args:
        path: the JSONL file.
        head: a hash the log should end with (``AuditLog.head`` kept elsewhere), checked in
            addition to the head file beside the log.
        key: the HMAC key the log was written with. ``None``: from :data:`KEY_ENV` if set,
            else, for a log that is keyed (or anchored as keyed), the installation's key
            (:func:`hammr.installation.installation_key`). A keyed log cannot be verified
            without its key, and a log that should be keyed but is not fails.
        anchor: ``None``: the log's own anchor in the state folder, checked when there is one
            (:attr:`AuditReport.anchor` says which); a path: that anchor file (to verify a copy
            or a moved log against the anchor of its original place, ``anchor_path(original)``);
            ``False``: no anchor.
        lock_timeout: seconds to wait for a writer's lock (the log is read under a shared lock).

    Returns:
        An :class:`AuditReport`; a bad record is reported there, never raised.

    Raises:
        InvalidInputError: there is no file at ``path`` (the message says what its anchor
            records, if it has one), the key is malformed, or ``anchor`` names no file;
            :class:`~hammr.errors.AuditLogError` (one of them): what is at ``path`` is no
            regular file (a directory, a named pipe, a device: refused without blocking) or
            cannot be read.
        BackendError: a writer held the log's lock for ``lock_timeout`` seconds.
    """
    file = Path(path)
    given = _key(key)
    where = _anchor_file(file, anchor)
    if not os.path.lexists(file):
        kept, _ = _read_anchor(where)
        said = "" if kept is None else f" {_missing_said(kept, where)}"
        raise InvalidInputError(f"There is no audit log at {file}.{said}")
    try:
        with _locked(file, exclusive=False, timeout=float(lock_timeout)) as f:
            raw = _read_all(f)
            state = _State(raw, _read_head(file), _read_anchor(where))
    except OSError as exc:
        raise AuditLogError(f"The audit log {file} cannot be read: {exc}.") from None
    secret = given
    if secret is None and (_keyed_bytes(raw) or (state.anchor[0] and state.anchor[0].keyed)):
        secret = installation_key(create=False)
    return _check(file, state, secret, where, head)


def _missing_said(kept: Anchor, where: Path | None) -> str:
    return (
        f"Its anchor {where} records {kept.records} records ending at {kept.head}: the log "
        "was deleted or moved. Restore it (a log moved on purpose is verified with "
        "verify(new_path, anchor=anchor_path(old_path)))."
    )


def _read_anchor(where: Path | None) -> tuple[Anchor | None, str | None]:
    return AUDIT.read(where) if where is not None else (None, None)


@dataclasses.dataclass(frozen=True)
class _State:
    """What a check reads: the log's bytes, its head file, its anchor (read together)."""

    raw: bytes
    head: tuple[dict[str, Any] | None, str | None]
    anchor: tuple[Anchor | None, str | None]


def _check(
    file: Path, state: _State, secret: bytes | None, where: Path | None, head: str | None
) -> AuditReport:
    """The report on a log's bytes, head file and anchor under ``secret`` (no fallback)."""
    raw = state.raw
    lines = raw.split(b"\n")
    complete = lines[-1] == b""
    if complete:
        lines.pop()
    parsed = [_parse_line(line) for line in lines]
    seqs = [rec.get("seq") if rec is not None else None for rec, _ in parsed]
    n = len(parsed)
    prev = GENESIS
    keyed: bool | None = None
    hashes: list[str] = []
    anchored = None if where is None else str(where)
    for i, (rec, problem) in enumerate(parsed):
        line_no, expected = i + 1, i + 1

        def bad(
            problem: str, line_no: int = line_no, head: str = prev, keyed: bool = bool(keyed)
        ) -> AuditReport:
            return AuditReport(
                False, n, head, line_no, f"line {line_no}: {problem}", keyed, anchored
            )

        if i == n - 1 and not complete:
            return bad("the last record is incomplete (the log was cut inside a line)")
        if rec is None:
            return bad(f"record {problem}")
        if rec["hash"] != _FORM.hash(rec):
            return bad(f"record {rec.get('seq')!r} was changed (its hash does not match)")
        seq = rec["seq"]
        if seq != expected:
            if isinstance(seq, int) and seq > expected and expected in seqs[i + 1 :]:
                where_at = seqs.index(expected, i + 1) + 1
                return bad(f"records were reordered: record {expected} is at line {where_at}")
            if isinstance(seq, int) and seq > expected:
                return bad(f"record {expected} was deleted (the next record is {seq})")
            return bad(f"records were reordered: record {seq!r} appears where {expected} should")
        if rec["prev"] != prev:
            return bad(
                f"record {expected - 1} (or this record) was changed and re-hashed: record "
                f"{expected} no longer links to record {expected - 1}",
                line_no=max(line_no - 1, 1),
            )
        has_mac = "mac" in rec
        if keyed is None:
            keyed = has_mac
        if has_mac != keyed:
            return bad("record is keyed differently from the records before it")
        if has_mac:
            if secret is None:
                return bad(f"the log is keyed: pass its key (key= or {KEY_ENV}) to verify it")
            if not mac_matches(secret, rec["hash"], rec["mac"]):
                return bad("record's HMAC does not match the key: it was forged or re-keyed")
        elif secret is not None:
            return bad("record has no HMAC, but a key was given: the log was rewritten unkeyed")
        prev = rec["hash"]
        hashes.append(prev)
    is_keyed = bool(keyed)

    def fail(problem: str, *, by_anchor: bool = False) -> AuditReport:
        return AuditReport(False, n, prev, n + 1, problem, is_keyed, anchored, by_anchor)

    if n == 0 and raw:
        return AuditReport(
            False, 0, GENESIS, 1, "line 1: the log holds no complete record", False, anchored
        )
    kept, problem = state.head
    if kept is None:
        if n:
            return fail(f"{problem}: a cut tail cannot be ruled out")
    else:
        tail = (
            f"the log ends at record {n} (hash {prev[:12]}), but its head file "
            f"{head_path(file).name} records {kept['records']} records ending at "
            f"{str(kept['head'])[:12]}: records were deleted from the end or the log was "
            "rewritten"
        )
        if kept["records"] != n or kept["head"] != prev:
            return fail(tail)
        if secret is not None and not mac_matches(secret, _head_text(n, prev), kept["mac"]):
            return fail(f"the head file {head_path(file).name}'s HMAC does not match the key")
    anchor, problem = state.anchor
    if problem is not None:
        return fail(problem, by_anchor=True)
    if anchor is not None and where is not None:
        problem = compare(anchor, hashes, is_keyed, where)
        if problem is not None:
            return fail(problem, by_anchor=True)
        if secret is not None and anchor.keyed and not AUDIT.signed_by(anchor, secret):
            return fail(f"its anchor {where}'s HMAC does not match the key", by_anchor=True)
    if head is not None and head != prev:
        return fail(
            f"the log ends at record {n} but not at the expected head "
            f"{head[:12]}: records were deleted from the end or the log was rewritten"
        )
    return AuditReport(True, n, prev, keyed=is_keyed, anchor=anchored)


verify_audit_log = verify


def _stamp(f: IO[bytes]) -> tuple[int, ...]:
    """Which file ``f`` is, its length and when it last changed (``st_ctime_ns``: any write,
    in place or appended, changes it, and no one but the system can set it)."""
    found = os.fstat(f.fileno())
    return (found.st_dev, found.st_ino, found.st_size, found.st_ctime_ns)


"""The same as :func:`verify` (the name exported by ``hammr``)."""


class AuditLog:
    """Append-only hash-chained JSONL log at ``path`` (created at its first record), its head
    beside it and its anchor in the state folder.

    An existing file is verified first (against its anchor too) and appended to; a broken one
    is refused, and so is a log that is missing while its head file or anchor says it held
    records (it was deleted): a refused open creates nothing. The first open of an existing
    log that has no anchor yet anchors it as it is.

    Args:
        path: the JSONL file.
        key: HMAC key (bytes or text, at least 16 bytes); ``None`` reads :data:`KEY_ENV`, and
            without either the log is unkeyed.
        fsync: flush every record (and its anchor) to disk before returning.
        lock_timeout: seconds to wait for another writer's lock before giving up.
        anchored: keep the log's anchor in the state folder (``False``: the head file beside
            the log only, which whoever can write the log's folder can roll back).

    Raises:
        InvalidInputError: the folder does not exist, the key is malformed, the state folder
            cannot be made, or the existing log fails :func:`verify` or was deleted.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        key: bytes | str | None = None,
        fsync: bool = False,
        lock_timeout: float = 10.0,
        anchored: bool = True,
    ) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise InvalidInputError(f"The folder {self.path.parent} does not exist.")
        if not isinstance(lock_timeout, (int, float)) or not 0 <= lock_timeout < 3600:
            raise InvalidInputError("lock_timeout must be seconds in [0, 3600).")
        self._key = _key(key)
        self._fsync = fsync
        self._timeout = float(lock_timeout)
        self._lock = threading.Lock()
        self._seq = 0
        self._head = GENESIS
        self._end = 0  # the log's length in bytes after this writer's last record
        self._last = b""  # that record's line, newline included
        self._stamp: tuple[int, ...] = ()  # the log's file, length and change time then
        self._anchor = anchor_path(self.path, create=True) if anchored else None
        if not os.path.lexists(self.path):
            self._refuse_missing()
            return
        with self._exclusive() as f, self._lock:
            self._load(f)
            if self._anchor is not None and not self._anchor.exists():
                self._write_anchor()

    def _read(self, f: IO[bytes]) -> _State:
        """The bytes of the open log ``f``, its head file and anchor (under the log's lock)."""
        return _State(_read_all(f), _read_head(self.path), _read_anchor(self._anchor))

    def _load(self, f: IO[bytes]) -> None:
        where = self._anchor if self._anchor is not None and self._anchor.exists() else None
        state = self._read(f)
        report = _check(self.path, state, self._key, where, None)
        if not report.ok:
            if report.by_anchor:
                advice = (
                    "Restore the log from a copy, or start a new log at another path (if you "
                    f"removed the log on purpose, remove its anchor {where} too)."
                )
            else:
                advice = "Move it aside and start a new log."
            raise AuditLogError(
                f"The audit log {self.path} fails verification ({report.problem}); refusing "
                f"to append to it. {advice}"
            )
        self._seq, self._head = report.records, report.head
        raw = state.raw
        self._end, self._last = len(raw), raw[raw.rfind(b"\n", 0, len(raw) - 1) + 1 :]
        self._stamp = _stamp(f)

    def _refuse_missing(self) -> None:
        """Refuse a log that is not there although its head file, its anchor or this writer
        says it held records (it was deleted or moved); otherwise it is a new log."""
        where = head_path(self.path)
        if os.path.lexists(where):
            raise AuditLogError(
                f"The audit log {self.path} is missing, but its head file {where} is there: "
                "the log was deleted or moved. Restore it, or move the head file aside too "
                "to start a new log here."
            )
        if self._seq:
            raise AuditLogError(
                f"The audit log {self.path} was deleted after this writer wrote {self._seq} "
                "records to it; nothing was written. Restore it, or open a new log."
            )
        kept, problem = _read_anchor(self._anchor)
        if problem is not None or (kept is not None and kept.records):
            said = problem or _missing_said(kept, self._anchor)  # type: ignore[arg-type]
            raise AuditLogError(
                f"The audit log {self.path} is missing: {said} To start a new log at this "
                f"path on purpose, remove that anchor first; nothing was written."
            )

    @property
    def head(self) -> str:
        """Hash of the last record written (keep it to detect truncation later)."""
        return self._head

    @property
    def keyed(self) -> bool:
        """Whether records carry an HMAC."""
        return self._key is not None

    @property
    def anchor_path(self) -> Path | None:
        """Where this log's anchor is kept in the state folder (``None``: not anchored)."""
        return self._anchor

    def __len__(self) -> int:
        return self._seq

    def verify(self) -> AuditReport:
        """:func:`verify` of this log with its own key and anchor (no key is looked up)."""
        where = self._anchor if self._anchor is not None and self._anchor.exists() else None
        if not os.path.lexists(self.path):
            raise InvalidInputError(f"There is no audit log at {self.path}.")
        with _locked(self.path, exclusive=False, timeout=self._timeout) as f:
            state = self._read(f)
        return _check(self.path, state, self._key, where, None)

    def describe(self, *, check: bool = True) -> dict[str, Any]:
        """What an operator's status shows of this log: its path, how many records it holds,
        its head, whether it is keyed and anchored (and where its anchor is kept), and, when
        ``check``, whether it verifies (:meth:`verify`; ``False``: this writer's own count and
        head, ``verified`` is ``None``)."""
        anchor = None if self._anchor is None else str(self._anchor)
        out: dict[str, Any] = {
            "path": str(self.path),
            "records": self._seq,
            "head": self._head,
            "keyed": self.keyed,
            "anchored": self._anchor is not None and self._anchor.exists(),
            "anchor": anchor,
            "verified": None,
            "problem": None,
        }
        if check and os.path.lexists(self.path):
            try:
                report = self.verify()
            except AuditLogError as exc:  # no regular file in the log's place
                out.update(verified=False, problem=str(exc))
                return out
            out.update(
                records=report.records,
                head=report.head,
                anchored=report.anchor is not None,
                verified=report.ok,
                problem=report.problem,
            )
        elif check:
            out.update(verified=True)  # nothing written yet: an empty log
        return out

    @contextmanager
    def _exclusive(self, create: bool = False) -> Iterator[IO[bytes]]:
        """The log file, opened for appending and exclusively locked against other writers."""
        with _locked(self.path, exclusive=True, timeout=self._timeout, create=create) as f:
            yield f

    def record(self, event: str, **data: Any) -> dict[str, Any]:
        """Append one record; returns it (with its ``seq`` and ``hash``).

        Args:
            event: lower-case name, e.g. ``"plan"``, ``"edit"``, ``"decision"``,
                ``"motion.step"``.
            **data: JSON-able values (pydantic models, enums, datetimes, tuples and numpy
                values are converted).

        Raises:
            InvalidInputError: a bad event name or a value that cannot be recorded; nothing is
                written.
            AuditLogError: (an InvalidInputError) the log was changed, cut, rolled back,
                replaced or deleted by someone else since this writer's last record, or what
                is at its path is no regular file; nothing is written.
            BackendError: another writer held the log's lock for ``lock_timeout`` seconds, or
                the head file or anchor could not be written (the record was).
        """
        if not isinstance(event, str) or not _EVENT.match(event):
            raise InvalidInputError(
                f"Event name {event!r} must be lower-case letters, digits, '_' or '.', "
                "starting with a letter (e.g. 'plan', 'motion.step')."
            )
        body = _plain(dict(data), "data")
        with self._lock, deferred():  # a record and its anchor are written whole, or not at all
            if not os.path.lexists(self.path):
                self._refuse_missing()
            with self._exclusive(create=True) as f:
                self._catch_up(f)
                unsealed = {
                    "seq": self._seq + 1,
                    "time": _dt.datetime.now(_dt.timezone.utc).isoformat(),
                    "event": event,
                    "data": body,
                    "prev": self._head,
                }
                rec = seal(unsealed, _FORM, self._key)
                line = _FORM.encode(rec) + b"\n"
                f.write(line)
                f.flush()
                if self._fsync:
                    os.fsync(f.fileno())
                self._seq += 1
                self._head = rec["hash"]
                self._end, self._last = f.tell(), line  # O_APPEND: the end of this record
                self._stamp = _stamp(f)
                self._write_head()
                self._write_anchor()
        return rec

    def _unchanged(self, f: IO[bytes]) -> bool:
        """Whether the open log ``f`` is as this writer left it: the same file, as long as it
        was, not changed since (its change time, which no one can set back, is the same), and
        with this writer's last record as its last line (two system calls)."""
        if _stamp(f) != self._stamp or os.fstat(f.fileno()).st_size != self._end:
            return False
        n = len(self._last)
        return os.pread(f.fileno(), n, self._end - n) == self._last

    def _catch_up(self, f: IO[bytes]) -> None:
        """Take up records another writer appended since this one last wrote, and refuse a log
        cut, rolled back, replaced or rewritten meanwhile (under the lock).

        The log itself, its head file and its anchor must all still end where this writer
        left them; otherwise the whole log is verified again, and must still hold this
        writer's last record where it wrote it.

        Raises:
            AuditLogError: the log fails verification, or no longer holds this writer's last
                record (it was cut or replaced under it, the head file left as it was).
        """
        kept, _ = _read_head(self.path)
        anchor, _ = _read_anchor(self._anchor)
        anchor_agrees = self._anchor is None or (
            anchor is not None and anchor.records == self._seq and anchor.head == self._head
        )
        if (
            anchor_agrees
            and kept is not None
            and kept["records"] == self._seq
            and kept["head"] == self._head
            and self._unchanged(f)
        ):
            return
        new = self._anchor is None or anchor is None or anchor.records == 0
        if kept is None and self._seq == 0 and self._end == 0 and new and self._unchanged(f):
            return
        seq, head, end, last = self._seq, self._head, self._end, self._last
        self._load(f)
        if self._seq < seq or _read_all(f)[end - len(last) : end] != last:
            self._seq, self._head, self._end, self._last = seq, head, end, last
            raise AuditLogError(
                f"The audit log {self.path} changed under this writer: it no longer holds "
                f"record {seq} (hash {head[:12]}) where this writer wrote it (it was cut, "
                "replaced or rewritten, and its head file and anchor agree with what is "
                "there now); nothing was written. Restore the log from a copy, or open a new "
                "log at another path."
            )

    def _write_head(self) -> None:
        """Replace the head file beside the log (mode 0644, as the log)."""
        signed = None if self._key is None else mac(self._key, _head_text(self._seq, self._head))
        blob = _FORM.text({"records": self._seq, "head": self._head, "mac": signed})
        where = head_path(self.path)
        try:
            replace_file(where, blob + "\n", mode=0o644, fsync=self._fsync)
        except OSError as exc:
            raise BackendError(
                f"The audit log's head file {where} cannot be written ({exc.strerror}); the "
                "last record was written, but the log no longer opens until its head file is "
                "repaired. Make the log's folder writable (remove what stands in the head "
                "file's place), then restore the log or open a new one."
            ) from None

    def _write_anchor(self) -> None:
        if self._anchor is not None:
            made = AUDIT.make(self.path, self._seq, self._head, self._key)
            write_anchor(self._anchor, made, fsync=self._fsync)
