"""The anchor of a chained log: its line count and last hash, kept in the installation's state
folder.

Whoever can write a log's folder can put an old log back, cut it, or replace it with another
consistent chain. The anchor is a copy of where the chain ended, kept in the installation's
state folder (:func:`hammr.installation.state_dir`), which that writer cannot reach. One file a
log, named by the SHA-256 of the log's absolute path (its folder resolved, its own name kept,
so a link put in place of the log does not lead to another anchor), in one subfolder a kind
of log, so that two kinds never share a file::

    <state folder>/anchors/audit-<SHA-256 hex>.json      an audit log (AUDIT)
    <state folder>/journals/<first 32 hex digits>.json   an evaluation journal (JOURNAL)

Each file is replaced atomically (:func:`hammr.chain.replace_file`) with mode 0600 in a folder
of mode 0700, and read strictly (:func:`hammr.chain.load_file`): exactly its kind's fields,
each of exactly its type. A keyed anchor holds ``mac``, the HMAC-SHA256 of its fields under the
log's key (:meth:`AnchorKind.signed_by`); what a log makes of its anchor is the log's own
business (:mod:`hammr.audit_anchor`, :mod:`hammr.evaluation.journal`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from pathlib import Path
from typing import Any

from hammr.chain import Form, load_file, mac, mac_matches, replace_file
from hammr.installation import state_dir

__all__ = ["AUDIT", "JOURNAL", "Anchor", "AnchorKind", "log_name"]


def log_name(log: str | os.PathLike[str]) -> str:
    """The absolute path an anchor names a log by: its folder resolved, its own name kept
    (a link in the log's place is not followed)."""
    file = Path(log).expanduser()
    return str(file.absolute().parent.resolve() / file.name)


@dataclasses.dataclass(frozen=True)
class Anchor:
    """A log's line count and last hash as its writer last left them.

    Attributes:
        name: the log's absolute path when it was anchored (:func:`log_name`).
        records: how many lines (records) the log held.
        head: the ``hash`` of its last line (:data:`hammr.chain.GENESIS` for none).
        keyed: whether the log's lines carry an HMAC.
        mac: HMAC-SHA256 of the fields above under the log's key, or ``None`` (unkeyed).
    """

    name: str
    records: int
    head: str
    keyed: bool
    mac: str | None = None


@dataclasses.dataclass(frozen=True)
class AnchorKind:
    """Where and how one kind of log keeps its anchors.

    Attributes:
        folder: the state folder's subfolder holding them (one a kind).
        prefix: what a file's name starts with, before the hex digest of the log's name.
        digits: how many hex digits of that digest the name holds.
        name_field: the field holding the log's name (``"path"``, ``"name"``).
        version: the format's version, kept in the file with ``keyed``; ``None``: the file
            holds neither, and the anchor is keyed exactly when it holds a MAC.
        form: the file's JSON text.
    """

    folder: str
    prefix: str
    digits: int
    name_field: str
    version: int | None
    form: Form

    def path(self, log: str | os.PathLike[str], *, create: bool = False) -> Path:
        """Where the anchor of the log at ``log`` is kept.

        Args:
            log: the log's path (relative paths are taken from the current folder).
            create: make the state folder and this kind's folder (mode 0700) if absent.

        Raises:
            InvalidInputError: the state folder cannot be made (see :func:`state_dir`).
        """
        folder = state_dir(create=create) / self.folder
        if create:
            folder.mkdir(mode=0o700, exist_ok=True)
        digest = hashlib.sha256(log_name(log).encode("utf-8", "surrogatepass")).hexdigest()
        return folder / f"{self.prefix}{digest[: self.digits]}.json"

    def make(
        self, log: str | os.PathLike[str], records: int, head: str, key: bytes | None
    ) -> Anchor:
        """The anchor of ``log`` at ``records`` lines ending at ``head``, signed with ``key``."""
        unsigned = Anchor(log_name(log), records, head, key is not None)
        if key is None:
            return unsigned
        return dataclasses.replace(unsigned, mac=mac(key, self._signed_text(unsigned)))

    def signed_by(self, anchor: Anchor, key: bytes) -> bool:
        """Whether ``anchor``'s ``mac`` is the HMAC of its fields under ``key``."""
        return mac_matches(key, self._signed_text(anchor), anchor.mac)

    def write(self, where: Path, anchor: Anchor, *, fsync: bool = False) -> None:
        """Replace the anchor file at ``where`` atomically (mode 0600).

        Raises:
            OSError: the file cannot be written.
        """
        replace_file(where, self.form.text(self._fields(anchor)) + "\n", fsync=fsync)

    def read(self, where: Path) -> tuple[Anchor | None, str | None]:
        """The anchor kept at ``where`` and ``None``; ``(None, None)`` when there is none; or
        ``None`` and a sentence saying what is wrong with the file. Never raises."""
        if not where.exists():
            return None, None
        data, problem = load_file(where)
        if problem == "cannot be read":
            return None, f"its anchor {where} is unreadable"
        anchor = self._from(data) if problem is None else None
        if anchor is None:
            return None, f"its anchor {where} is malformed"
        return anchor, None

    def _fields(self, anchor: Anchor) -> dict[str, Any]:
        out = {self.name_field: anchor.name, "records": anchor.records, "head": anchor.head}
        if self.version is not None:
            out.update(version=self.version, keyed=anchor.keyed)
        return {**out, "mac": anchor.mac}

    def _from(self, data: Any) -> Anchor | None:
        fields = {self.name_field, "records", "head", "mac"}
        if self.version is not None:
            fields |= {"version", "keyed"}
        ok = (
            isinstance(data, dict)
            and set(data) == fields
            and isinstance(data[self.name_field], str)
            and type(data["records"]) is int
            and data["records"] >= 0
            and isinstance(data["head"], str)
            and (data["mac"] is None or isinstance(data["mac"], str))
            and (self.version is None or data["version"] == self.version)
            and (self.version is None or type(data["keyed"]) is bool)
        )
        if not ok:
            return None
        keyed = data["keyed"] if self.version is not None else data["mac"] is not None
        return Anchor(data[self.name_field], data["records"], data["head"], keyed, data["mac"])

    def _signed_text(self, anchor: Anchor) -> str:
        core = f"{anchor.name}:{anchor.records}:{anchor.head}"
        if self.version is None:
            return core
        return f"{self.version}:{core}:{int(anchor.keyed)}"


AUDIT = AnchorKind(
    folder="anchors",
    prefix="audit-",
    digits=64,
    name_field="path",
    version=1,
    form=Form((",", ":"), ascii=True),
)
"""The anchors of audit logs (:mod:`hammr.audit`)."""

JOURNAL = AnchorKind(
    folder="journals",
    prefix="",
    digits=32,
    name_field="name",
    version=None,
    form=Form((", ", ": "), ascii=True),
)
"""The anchors of evaluation journals (:mod:`hammr.evaluation.journal`)."""
