"""An append-only, hash-chained JSONL audit log.

One JSON object per line::

    {"seq": 1, "time": "2026-...Z", "event": "plan", "data": {...},
     "prev": "<hash of record seq-1, or 64 zeros>", "hash": "<SHA-256 of this record>"}

``hash`` is the SHA-256 hex of the canonical JSON (sorted keys, no spaces) of the record
without its ``hash``. :func:`verify` recomputes every hash and link and names the first
record that was changed, deleted or reordered. Records removed from the *end* leave a valid
shorter chain; pass the ``head`` hash you kept (``AuditLog.head``) to detect that too.

One writer per file: :class:`AuditLog` is safe across threads, not across processes.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import hashlib
import json
import math
import os
import re
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from hammr.errors import InvalidInputError

__all__ = ["GENESIS", "AuditLog", "AuditReport", "verify", "verify_audit_log"]

GENESIS = "0" * 64
"""The ``prev`` of the first record."""

_EVENT = re.compile(r"^[a-z][a-z0-9_.]{0,63}$")
_KEYS = {"seq", "time", "event", "data", "prev", "hash"}


def _canonical(record: Mapping[str, Any]) -> str:
    return json.dumps(record, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def _hash(record: Mapping[str, Any]) -> str:
    body = {k: v for k, v in record.items() if k != "hash"}
    return hashlib.sha256(_canonical(body).encode("utf-8")).hexdigest()


def _plain(value: Any, where: str) -> Any:
    """``value`` as JSON data (models, enums, dataclasses, datetimes and tuples converted)."""
    if value is None or isinstance(value, (bool, str, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidInputError(f"{where} is {value}; audit records hold finite numbers.")
        return value
    if isinstance(value, BaseModel):
        return _plain(value.model_dump(mode="json"), where)
    if isinstance(value, enum.Enum):
        return _plain(value.value, where)
    if isinstance(value, (_dt.datetime, _dt.date)):
        return value.isoformat()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _plain(dataclasses.asdict(value), where)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise InvalidInputError(f"{where} has a non-text key {key!r}; use str keys.")
            out[key] = _plain(item, f"{where}.{key}")
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(item, f"{where}[{i}]") for i, item in enumerate(value)]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _plain(value.tolist(), where)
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
    """

    ok: bool
    records: int
    head: str
    first_bad: int | None = None
    problem: str | None = None

    def __bool__(self) -> bool:
        return self.ok


def verify(path: str | os.PathLike[str], *, head: str | None = None) -> AuditReport:
    """Check an audit log's hash chain.

    Args:
        path: the JSONL file.
        head: the hash the log should end with (``AuditLog.head`` kept elsewhere); detects
            records deleted from the end and a rewritten chain.

    Raises:
        InvalidInputError: there is no file at ``path``.
    """
    file = Path(path)
    if not file.is_file():
        raise InvalidInputError(f"There is no audit log at {file}.")
    lines = file.read_text(encoding="utf-8").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    records: list[dict[str, Any] | None] = []
    for line in lines:
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            rec = None
        records.append(rec if isinstance(rec, dict) else None)
    seqs = [r.get("seq") if r is not None else None for r in records]

    prev = GENESIS
    for i, rec in enumerate(records):
        line_no, expected = i + 1, i + 1

        def bad(problem: str, line_no: int = line_no, head: str = prev) -> AuditReport:
            return AuditReport(False, len(records), head, line_no, f"line {line_no}: {problem}")

        if rec is None or set(rec) != _KEYS:
            return bad("record was changed (it is not a complete audit record)")
        if rec["hash"] != _hash(rec):
            return bad(f"record {rec.get('seq')!r} was changed (its hash does not match)")
        seq = rec["seq"]
        if seq != expected:
            if isinstance(seq, int) and seq > expected and expected in seqs[i + 1 :]:
                where = seqs.index(expected, i + 1) + 1
                return bad(f"records were reordered: record {expected} is at line {where}")
            if isinstance(seq, int) and seq > expected:
                return bad(f"record {expected} was deleted (the next record is {seq})")
            return bad(f"records were reordered: record {seq!r} appears where {expected} should")
        if rec["prev"] != prev:
            return bad(
                f"record {expected - 1} (or this record) was changed and re-hashed: record "
                f"{expected} no longer links to record {expected - 1}",
                line_no=max(line_no - 1, 1),
            )
        prev = rec["hash"]
    if head is not None and head != prev:
        return AuditReport(
            False,
            len(records),
            prev,
            len(records) + 1,
            f"the log ends at record {len(records)} but not at the expected head "
            f"{head[:12]}: records were deleted from the end or the log was rewritten",
        )
    return AuditReport(True, len(records), prev)


verify_audit_log = verify
"""The same as :func:`verify` (the name exported by ``hammr``)."""


class AuditLog:
    """Append-only hash-chained JSONL log at ``path`` (created if absent).

    An existing file is verified first and appended to; a broken one is refused.

    Raises:
        InvalidInputError: the folder does not exist, or the existing log fails
            :func:`verify`.
    """

    def __init__(self, path: str | os.PathLike[str], *, fsync: bool = False) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise InvalidInputError(f"The folder {self.path.parent} does not exist.")
        self._fsync = fsync
        self._lock = threading.Lock()
        self._seq = 0
        self._head = GENESIS
        if self.path.exists():
            report = verify(self.path)
            if not report.ok:
                raise InvalidInputError(
                    f"The audit log {self.path} fails verification ({report.problem}); refusing "
                    "to append to it. Move it aside and start a new log."
                )
            self._seq, self._head = report.records, report.head

    @property
    def head(self) -> str:
        """Hash of the last record written (keep it to detect truncation later)."""
        return self._head

    def __len__(self) -> int:
        return self._seq

    def record(self, event: str, **data: Any) -> dict[str, Any]:
        """Append one record; returns it (with its ``seq`` and ``hash``).

        Args:
            event: lower-case name, e.g. ``"plan"``, ``"edit"``, ``"decision"``,
                ``"motion.step"``.
            **data: JSON-able values (pydantic models, enums, datetimes, tuples and numpy
                values are converted).

        Raises:
            InvalidInputError: a bad event name or a value that cannot be recorded; nothing
                is written.
        """
        if not isinstance(event, str) or not _EVENT.match(event):
            raise InvalidInputError(
                f"Event name {event!r} must be lower-case letters, digits, '_' or '.', "
                "starting with a letter (e.g. 'plan', 'motion.step')."
            )
        body = _plain(dict(data), "data")
        with self._lock:
            rec: dict[str, Any] = {
                "seq": self._seq + 1,
                "time": _dt.datetime.now(_dt.timezone.utc).isoformat(),
                "event": event,
                "data": body,
                "prev": self._head,
            }
            rec["hash"] = _hash(rec)
            line = _canonical(rec) + "\n"
            with self.path.open("a", encoding="utf-8") as f:
                f.write(line)
                f.flush()
                if self._fsync:
                    os.fsync(f.fileno())
            self._seq += 1
            self._head = rec["hash"]
        return rec
