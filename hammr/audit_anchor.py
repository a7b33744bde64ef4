"""The anchor of an audit log: its record count and last hash, kept in the state folder.

The head file beside a log (``<log>.head``) lives where the log lives, so whoever can write the
log's folder can put an old head back with an old log (a rollback) or rewrite both (a forged
tail). The anchor is a copy of the head kept in the installation's state folder
(:func:`hammr.installation.state_dir`), which that writer cannot reach::

    <state folder>/anchors/audit-<SHA-256 of the log's absolute path>.json
    {"head":"<last hash>","keyed":true,"mac":"<HMAC or null>","path":"/abs/log.jsonl",
     "records":15,"version":1}

It is rewritten atomically (a new file renamed over the old one, mode 0600) under the log's lock
after every append, so two writers sharing a state folder keep one anchor. ``mac`` is the
HMAC-SHA256 of the anchor's other fields under the log's key (``null`` for an unkeyed log). The
file itself is the shared mechanism of :mod:`hammr.anchor` (:data:`hammr.anchor.AUDIT`); this
module says what an audit log's anchor means: where it is, and what is wrong with a log that
does not end where its anchor says.

The anchor is found by the log's path (its folder resolved, the file name as given, so a link
put in place of the log does not lead to another anchor): a log moved or copied elsewhere has
no anchor of its own there until it is opened for writing; verify a copy against the original's
anchor with ``verify(copy, anchor=anchor_path(original))``.
"""

from __future__ import annotations

import os
from pathlib import Path

from hammr.anchor import AUDIT, Anchor
from hammr.chain import GENESIS
from hammr.errors import BackendError

__all__ = ["anchor_path", "compare", "write_anchor"]


def anchor_path(log: str | os.PathLike[str], *, create: bool = False) -> Path:
    """Where the anchor of the audit log at ``log`` is kept in the state folder.

    Args:
        log: the log's path (relative paths are taken from the current folder).
        create: make the state folder and its ``anchors`` folder (mode 0700) if absent.

    Raises:
        InvalidInputError: the state folder cannot be made (see :func:`state_dir`).
    """
    return AUDIT.path(log, create=create)


def write_anchor(where: Path, anchor: Anchor, *, fsync: bool = False) -> None:
    """Replace the anchor at ``where`` atomically (mode 0600).

    Raises:
        BackendError: the state folder cannot be written.
    """
    try:
        AUDIT.write(where, anchor, fsync=fsync)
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
    last = hashes[kept - 1] if kept else GENESIS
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
