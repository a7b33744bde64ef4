"""What a hash-chained, optionally keyed JSONL log needs, whatever it records.

Each line of such a log holds the SHA-256 of its own canonical text (``hash``), the hash of the
line before (``prev``, :data:`GENESIS` for the first) and, when keyed, the HMAC-SHA256 of its
hash under a key (``mac``). An *anchor* kept elsewhere (in the installation's state folder,
which the attacker of the log cannot write) holds the number of lines and the last hash, so
that a cut or replaced log is seen too.

This module holds the pieces: the digests, strict JSON reading of a line's bytes (no
duplicate keys, no NaN or infinities, no nesting bombs) and the anchor file. Each log decides
its own canonical form and its own fields.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "GENESIS",
    "Anchor",
    "digest",
    "loads_strict",
    "mac",
    "mac_matches",
    "read_anchor",
    "write_anchor",
]

GENESIS = "0" * 64
"""The ``prev`` of a chain's first line."""


def digest(text: str) -> str:
    """SHA-256 hex of ``text`` (UTF-8)."""
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def mac(key: bytes, text: str) -> str:
    """HMAC-SHA256 hex of ``text`` (UTF-8) under ``key``."""
    return hmac.new(key, text.encode("utf-8", "surrogatepass"), hashlib.sha256).hexdigest()


def mac_matches(key: bytes, text: str, given: object) -> bool:
    """``given`` is the HMAC of ``text`` under ``key`` (compared in constant time)."""
    return isinstance(given, str) and hmac.compare_digest(given, mac(key, text))


class _Duplicate(ValueError):
    pass


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _Duplicate(key)
        out[key] = value
    return out


class _NotFinite(ValueError):
    pass


def _no_constants(name: str) -> Any:
    raise _NotFinite(name)


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _NotFinite(text)
    return value


def loads_strict(raw: bytes) -> tuple[Any, str | None]:
    """The JSON value in ``raw`` and ``None``, or ``None`` and what is wrong with the bytes.

    Refused: invalid UTF-8, a key given twice in one object, ``NaN``, ``Infinity`` or a number
    too large for a float, and anything else :func:`json.loads` refuses (nesting too deep
    included). Never raises.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        return None, f"is not valid UTF-8 (byte {exc.start})"
    try:
        value = json.loads(
            text,
            object_pairs_hook=_no_duplicates,
            parse_constant=_no_constants,
            parse_float=_finite,
        )
    except _Duplicate as exc:
        return None, f"has the key {exc.args[0]!r} twice"
    except _NotFinite as exc:
        return None, f"holds {exc.args[0]}, which is not a finite number"
    except (ValueError, RecursionError):
        return None, "is not JSON"
    return value, None


@dataclass(frozen=True)
class Anchor:
    """Where a chain ended when it was last written: ``records`` lines, the last ``head``.

    Attributes:
        records: number of lines in the chain.
        head: ``hash`` of its last line (:data:`GENESIS` for none).
    """

    records: int
    head: str


def _anchor_text(records: int, head: str, name: str) -> str:
    return f"{name}:{records}:{head}"


def write_anchor(where: Path, anchor: Anchor, *, key: bytes | None, name: str) -> None:
    """Write ``anchor`` to the file ``where`` atomically (a temporary file, then a rename).

    Args:
        where: the anchor file (its folder is created, mode 0700).
        anchor: what to keep.
        key: HMAC key of the anchor's own MAC, or ``None``.
        name: what the anchor is for (a log's path), kept in it and covered by its MAC.

    Raises:
        OSError: the folder or the file cannot be written.
    """
    where.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    blob = {
        "name": name,
        "records": anchor.records,
        "head": anchor.head,
        "mac": None if key is None else mac(key, _anchor_text(anchor.records, anchor.head, name)),
    }
    tmp = where.with_name(f"{where.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(blob, sort_keys=True) + "\n", encoding="utf-8")
    os.replace(tmp, where)


def read_anchor(where: Path, *, key: bytes | None, name: str) -> tuple[Anchor | None, str | None]:
    """The anchor at ``where`` and ``None``; or ``None`` and why there is none usable.

    ``(None, None)``: no anchor was ever written there. Never raises.
    """
    if not where.exists():
        return None, None
    try:
        raw = where.read_bytes()
    except OSError:
        return None, f"the anchor {where} cannot be read"
    data, problem = loads_strict(raw)
    ok = (
        problem is None
        and isinstance(data, dict)
        and set(data) == {"name", "records", "head", "mac"}
        and data["name"] == name
        and type(data["records"]) is int
        and data["records"] >= 0
        and isinstance(data["head"], str)
    )
    if not ok:
        return None, f"the anchor {where} is malformed"
    text = _anchor_text(data["records"], data["head"], name)
    if key is not None and not mac_matches(key, text, data["mac"]):
        return None, f"the anchor {where} does not match this installation's key"
    return Anchor(data["records"], data["head"]), None
