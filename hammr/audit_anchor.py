"""The anchor of an audit log: its record count and last hash, kept in the state folder.

The head file beside a log (``<log>.head``) lives where the log lives, so whoever can write the
log's folder can put an old head back with an old log (a rollback) or rewrite both (a forged
tail). The anchor is a copy of the head kept in the installation's state folder
(:func:`hammr.installation.state_dir`), which that writer cannot reach::

    <state folder>/anchors/audit-<SHA-256 of the log's absolute path>.json
    {"head":"<last hash>","keyed":true,"mac":"<HMAC or null>","path":"/abs/log.jsonl",
     "records":15,"version":1}

It is rewritten atomically (a new file renamed over the old one) under the log's lock after
every append, so two writers sharing a state folder keep one anchor. ``mac`` is the HMAC-SHA256
of the anchor's other fields under the log's key (``null`` for an unkeyed log).

The anchor is found by the log's path (its folder resolved, the file name as given, so a link
put in place of the log does not lead to another anchor): a log moved or copied elsewhere has
no anchor of its own there until it is opened for writing; verify a copy against the original's
anchor with ``verify(copy, anchor=anchor_path(original))``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import hmac
import json
import os
from pathlib import Path
from typing import Any

from hammr.errors import BackendError
from hammr.installation import state_dir

__all__ = ["Anchor", "anchor_path", "compare", "read_anchor", "write_anchor"]

_FOLDER = "anchors"
_VERSION = 1
_FIELDS = {"version", "path", "records", "head", "keyed", "mac"}


def _log_name(log: str | os.PathLike[str]) -> str:
    """The log's absolute path: its folder resolved, its own name kept (links not followed)."""
    file = Path(log).expanduser()
    return str(file.absolute().parent.resolve() / file.name)


def anchor_path(log: str | os.PathLike[str], *, create: bool = False) -> Path:
    """Where the anchor of the audit log at ``log`` is kept in the state folder.

    Args:
        log: the log's path (relative paths are taken from the current folder).
        create: make the state folder and its ``anchors`` folder (mode 0700) if absent.

    Raises:
        InvalidInputError: the state folder cannot be made (see :func:`state_dir`).
    """
    folder = state_dir(create=create) / _FOLDER
    if create:
        folder.mkdir(mode=0o700, exist_ok=True)
    digest = hashlib.sha256(_log_name(log).encode("utf-8")).hexdigest()
    return folder / f"audit-{digest}.json"


@dataclasses.dataclass(frozen=True)
class Anchor:
    """A log's record count and last hash as its writer last left them.

    Attributes:
        path: the log's absolute path when it was anchored.
        records: how many records the log held.
        head: the hash of its last record (64 zeros for none).
        keyed: whether its records carry an HMAC.
        mac: HMAC-SHA256 of the fields above under the log's key, or ``None`` (unkeyed).
    """

    path: str
    records: int
    head: str
    keyed: bool
    mac: str | None = None

    @classmethod
    def make(
        cls, log: str | os.PathLike[str], records: int, head: str, key: bytes | None
    ) -> Anchor:
        """The anchor of ``log`` at ``records`` records ending at ``head``, signed with ``key``."""
        unsigned = cls(_log_name(log), records, head, key is not None)
        return unsigned if key is None else dataclasses.replace(unsigned, mac=unsigned.sign(key))

    def sign(self, key: bytes) -> str:
        """The HMAC of this anchor's fields (all but ``mac``) under ``key``."""
        text = f"{_VERSION}:{self.path}:{self.records}:{self.head}:{int(self.keyed)}"
        return hmac.new(key, text.encode("utf-8"), hashlib.sha256).hexdigest()

    def signed_by(self, key: bytes) -> bool:
        """Whether ``mac`` is this anchor's HMAC under ``key``."""
        return isinstance(self.mac, str) and hmac.compare_digest(self.mac, self.sign(key))

    def to_json(self) -> str:
        """The anchor file's text (canonical JSON and a newline)."""
        data = {"version": _VERSION, **dataclasses.asdict(self)}
        return json.dumps(data, sort_keys=True, separators=(",", ":")) + "\n"


def read_anchor(where: Path) -> tuple[Anchor | None, str | None]:
    """The anchor kept at ``where`` and ``None``, ``(None, None)`` when there is none, or
    ``None`` and a sentence saying what is wrong with the file."""
    if not where.exists():
        return None, None
    try:
        data: Any = json.loads(where.read_bytes().decode("utf-8"))
    except (OSError, ValueError):
        return None, f"its anchor {where} is unreadable"
    ok = (
        isinstance(data, dict)
        and set(data) == _FIELDS
        and data["version"] == _VERSION
        and isinstance(data["path"], str)
        and type(data["records"]) is int
        and data["records"] >= 0
        and isinstance(data["head"], str)
        and type(data["keyed"]) is bool
        and (data["mac"] is None or isinstance(data["mac"], str))
    )
    if not ok:
        return None, f"its anchor {where} is malformed"
    del data["version"]
    return Anchor(**data), None


def write_anchor(where: Path, anchor: Anchor, *, fsync: bool = False) -> None:
    """Replace the anchor at ``where`` atomically (mode 0600).

    Raises:
        BackendError: the state folder cannot be written.
    """
    tmp = where.with_name(f"{where.name}.{os.getpid()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(anchor.to_json())
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, where)
    except OSError as exc:
        raise BackendError(
            f"The audit log's anchor {where} cannot be written ({exc.strerror}); the last "
            "record was written but is not anchored. Make the state folder writable; the log "
            "then opens only after its extra records are checked."
        ) from None


def compare(anchor: Anchor, hashes: list[str], keyed: bool, where: Path) -> str | None:
    """What is wrong with a log whose records' hashes are ``hashes`` (in order) and whose
    records are ``keyed``, by its anchor kept at ``where``; ``None`` when they agree."""
    n, kept = len(hashes), anchor.records
    said = (
        f"its anchor in {where.parent} ({where.name}) records {kept} records ending at "
        f"{anchor.head}"
    )
    if n and keyed != anchor.keyed:
        had, has = ("keyed", "unkeyed") if anchor.keyed else ("unkeyed", "keyed")
        return f"the log was rewritten: {said} of a {had} log, but the log is {has}"
    if n < kept:
        return (
            f"the log was rolled back: {said}, but the log ends at record {n}: records were "
            "deleted from the end and an older head file put back, or the log was replaced"
        )
    last = hashes[kept - 1] if kept else "0" * 64
    if last != anchor.head:
        return (
            f"the log was rewritten: {said}, but record {kept} of the log is {last}: it was "
            "replaced or re-hashed"
        )
    if n > kept:
        return (
            f"the log has {n} records, but {said}: records were appended by someone else, "
            "or a writer stopped between a record and its anchor"
        )
    return None
