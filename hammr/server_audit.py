"""The audit log of a process that holds a robot (``hammr serve``, ``python -m hammr.mcp``).

Such a process is the boundary the approval guarantees rest on, so its log is keyed and kept in
the installation's state folder unless the operator says otherwise:

- the key is :data:`hammr.audit.KEY_ENV` when set, else the installation's key
  (:func:`hammr.installation.installation_key`, made once with mode 0600); ``unkeyed=True``
  (``--audit-unkeyed``) writes records without an HMAC, and a record written as the server
  starts says so (:data:`UNKEYED_EVENT`, with :func:`note_key`);
- the log is ``<state folder>/audit/<server>-<UTC time>-<6 hex>.jsonl`` unless a path is given.

Every log is anchored in the state folder (:mod:`hammr.audit_anchor`) whatever its key.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from hammr.audit import KEY_ENV, AuditLog
from hammr.errors import InvalidInputError
from hammr.installation import installation_key, state_dir

__all__ = [
    "UNKEYED_EVENT",
    "AuditKey",
    "default_audit_path",
    "note_key",
    "open_server_audit",
    "server_key",
]

UNKEYED_EVENT = "audit.unkeyed"
"""The event a server records when the operator chose an unkeyed log."""

L = TypeVar("L", bound=AuditLog)


@dataclasses.dataclass(frozen=True)
class AuditKey:
    """The key a server's log is written with and where it came from (for the operator)."""

    key: bytes | None
    source: str


def server_key(*, unkeyed: bool = False) -> AuditKey:
    """The key of a server's audit log: :data:`KEY_ENV`, else the installation's key.

    Args:
        unkeyed: the operator's explicit choice of a log without an HMAC.

    Raises:
        InvalidInputError: ``unkeyed`` while :data:`KEY_ENV` is set (the two contradict), or
            the installation key cannot be made or read.
    """
    given = os.environ.get(KEY_ENV) or None
    if unkeyed:
        if given is not None:
            raise InvalidInputError(
                f"--audit-unkeyed and {KEY_ENV} contradict each other; unset {KEY_ENV} for an "
                "unkeyed log, or drop --audit-unkeyed for one keyed with it."
            )
        return AuditKey(None, "unkeyed (--audit-unkeyed)")
    if given is not None:
        return AuditKey(given.encode("utf-8"), f"keyed with {KEY_ENV}")
    key = installation_key()
    assert key is not None  # create=True makes one or raises
    return AuditKey(key, f"keyed with the installation key in {state_dir()}")


def default_audit_path(server: str) -> Path:
    """A new log's path in the state folder's ``audit`` folder (made, mode 0700, if absent).

    Args:
        server: the name the file starts with (``"console"``, ``"mcp"``).
    """
    folder = state_dir() / "audit"
    folder.mkdir(mode=0o700, exist_ok=True)
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return folder / f"{server}-{stamp}-{secrets.token_hex(3)}.jsonl"


def open_server_audit(
    path: str | os.PathLike[str] | None,
    *,
    server: str,
    unkeyed: bool = False,
    factory: Callable[..., L] = AuditLog,  # type: ignore[assignment]
) -> tuple[L, AuditKey]:
    """A server's audit log (``factory(path, key=...)``) and the key it is written with.

    Args:
        path: the log (appended to when it exists); ``None``: :func:`default_audit_path`.
        server: the server's name, for the default file name.
        unkeyed: write records without an HMAC (the caller records :data:`UNKEYED_EVENT`
            with :func:`note_key`).
        factory: the :class:`AuditLog` class to open it with.

    Raises:
        InvalidInputError: see :func:`server_key`; or the log cannot be opened (it fails
            verification, is rolled back against its anchor, or was deleted).
    """
    choice = server_key(unkeyed=unkeyed)
    where = Path(path) if path is not None else default_audit_path(server)
    return factory(where, key=choice.key), choice


def note_key(log: AuditLog, choice: AuditKey, *, server: str) -> None:
    """Record an unkeyed choice in the log (a keyed log needs no record of its key)."""
    if choice.key is None:
        log.record(UNKEYED_EVENT, server=server, reason="the operator chose --audit-unkeyed")
