"""What a hash-chained, optionally keyed JSONL log needs, whatever it records.

Each line of such a log is one JSON object in the log's canonical form (:class:`Form`). It
holds the SHA-256 of its own canonical text without ``hash`` and ``mac`` (``hash``), the hash of
the line before (``prev``, :data:`GENESIS` for the first) and, when keyed, the HMAC-SHA256 of
its hash under a key (``mac``): :func:`seal` adds both. Lines are read back with
:func:`loads_strict` (no duplicate keys, no NaN or infinities, no nesting bombs). The small
files a log keeps beside itself or in the state folder (a head, an anchor: see
:mod:`hammr.anchor`) are replaced whole with :func:`replace_file` and read with
:func:`load_file`.

The audit log (:mod:`hammr.audit`) and the evaluation journal
(:mod:`hammr.evaluation.journal`) are both built from these pieces; each decides its own fields
and its own form.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import math
import os
import re
import secrets
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hammr.errors import InvalidInputError
from hammr.regular_file import open_regular

__all__ = [
    "COMPACT_UTF8",
    "GENESIS",
    "MAX_DEPTH",
    "MAX_SMALL_FILE",
    "MIN_KEY_BYTES",
    "SPACED_ASCII",
    "Form",
    "digest",
    "load_file",
    "loads_strict",
    "log_key",
    "mac",
    "mac_matches",
    "nested_deeper",
    "replace_file",
    "seal",
]

GENESIS = "0" * 64
"""The ``prev`` of a chain's first line."""

MIN_KEY_BYTES = 16
"""The shortest key a log accepts."""

MAX_DEPTH = 100
"""How deeply a line's arrays and objects may nest (the line's own object is 1): far more than
any record holds, and a tenth of Python's default recursion limit, so a line a log wrote reads
back the same from any ordinary depth of calls, not only from where it was tried."""

_SPECIAL = re.compile(r'["\\\[\]{}]')

_UNSEALED = ("hash", "mac")


@dataclass(frozen=True)
class Form:
    """One canonical JSON text of a value: keys sorted, no NaN or infinities.

    A log chooses its form once (its separators, and whether text outside ASCII is escaped)
    and writes every line in it; a line read back whose bytes are not its value's canonical
    text was rewritten.

    Attributes:
        separators: between items and between a key and its value.
        ascii: escape every character outside ASCII (``\\u00e9``); ``False``: UTF-8 as is.
    """

    separators: tuple[str, str]
    ascii: bool

    def text(self, value: Any) -> str:
        """The canonical text of ``value``.

        Raises:
            ValueError: ``value`` holds NaN or an infinity (or is nested too deep:
                ``RecursionError``); TypeError: it holds what JSON cannot.
        """
        return json.dumps(
            value,
            sort_keys=True,
            separators=self.separators,
            ensure_ascii=self.ascii,
            allow_nan=False,
        )

    def encode(self, value: Any) -> bytes:
        """The canonical text of ``value`` as UTF-8 bytes (what a line holds, without its newline).

        Raises:
            ValueError: as :meth:`text`, or the text holds a lone surrogate (which UTF-8 cannot
                hold: ``UnicodeEncodeError``).
        """
        return self.text(value).encode("utf-8")

    def hash(self, entry: Mapping[str, Any]) -> str:
        """SHA-256 hex of the canonical bytes of ``entry`` without its ``hash`` and ``mac``."""
        body = {k: v for k, v in entry.items() if k not in _UNSEALED}
        return hashlib.sha256(self.encode(body)).hexdigest()


COMPACT_UTF8 = Form((",", ":"), ascii=False)
"""The audit log's form: no spaces, UTF-8 as is."""

SPACED_ASCII = Form((", ", ": "), ascii=True)
"""The evaluation journal's form: JSON's default separators, ASCII only."""


def digest(text: str) -> str:
    """SHA-256 hex of ``text`` (UTF-8)."""
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def mac(key: bytes, text: str) -> str:
    """HMAC-SHA256 hex of ``text`` (UTF-8) under ``key``."""
    return hmac.new(key, text.encode("utf-8", "surrogatepass"), hashlib.sha256).hexdigest()


def mac_matches(key: bytes, text: str, given: object) -> bool:
    """``given`` is the HMAC of ``text`` under ``key`` (compared in constant time)."""
    return isinstance(given, str) and hmac.compare_digest(given, mac(key, text))


def seal(entry: Mapping[str, Any], form: Form, key: bytes | None) -> dict[str, Any]:
    """``entry`` with its ``hash`` in ``form`` and, under ``key``, the ``mac`` of that hash."""
    out = dict(entry)
    out["hash"] = form.hash(out)
    if key is not None:
        out["mac"] = mac(key, out["hash"])
    return out


def log_key(
    given: bytes | str | None, *, env: str | None = None, what: str = "A log's key"
) -> bytes | None:
    """The key a log is written or checked with: ``given``, else the text of the environment
    variable ``env`` (when named and set), else ``None`` (unkeyed).

    Args:
        given: the key (text is taken as UTF-8).
        env: the environment variable to read when ``given`` is ``None``.
        what: how the error names the key (``"An audit key"``).

    Raises:
        InvalidInputError: the key is shorter than :data:`MIN_KEY_BYTES` or not text or bytes.
    """
    if given is None and env is not None:
        given = os.environ.get(env) or None
    if given is None:
        return None
    if isinstance(given, str):
        given = given.encode("utf-8")
    if not isinstance(given, bytes) or len(given) < MIN_KEY_BYTES:
        source = "key=" if env is None else f"key= or {env}"
        raise InvalidInputError(
            f"{what} must be at least {MIN_KEY_BYTES} bytes of text or bytes (from {source})."
        )
    return given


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


def nested_deeper(text: str, limit: int = MAX_DEPTH) -> bool:
    """Whether the JSON ``text`` nests arrays and objects deeper than ``limit`` (brackets inside
    strings do not count). Linear in the text; a text with few brackets is not scanned."""
    if text.count("[") + text.count("{") <= limit:
        return False
    depth, in_string, escaped = 0, False, -1
    for match in _SPECIAL.finditer(text):
        at, char = match.start(), match.group()
        if in_string:
            if at == escaped:
                continue
            if char == "\\":
                escaped = at + 1
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            if depth > limit:
                return True
        elif char in "]}":
            depth -= 1
    return False


def loads_strict(raw: bytes) -> tuple[Any, str | None]:
    """The JSON value in ``raw`` and ``None``, or ``None`` and what is wrong with the bytes.

    Refused: invalid UTF-8, nesting deeper than :data:`MAX_DEPTH`, a key given twice in one
    object, ``NaN``, ``Infinity`` or a number too large for a float, and anything else
    :func:`json.loads` refuses. Never raises.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        return None, f"is not valid UTF-8 (byte {exc.start})"
    if nested_deeper(text):
        return None, f"is nested deeper than {MAX_DEPTH} levels"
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


MAX_SMALL_FILE = 64 * 1024
"""The most bytes :func:`load_file` reads: a head or an anchor is well under a kilobyte."""


def load_file(where: Path) -> tuple[Any, str | None]:
    """The JSON value of the small file at ``where`` (read as :func:`loads_strict` reads a
    line) and ``None``, or ``None`` and what is wrong (``"cannot be read"`` or
    :func:`loads_strict`'s sentence). Never raises, and never blocks: a named pipe, a
    directory, a device or a link in the file's place cannot be read (such files are only
    ever replaced by renaming, never linked), and neither can a file larger than
    :data:`MAX_SMALL_FILE`."""
    try:
        fd = open_regular(where, follow=False)
    except OSError:
        return None, "cannot be read"
    try:
        with os.fdopen(fd, "rb") as f:
            raw = f.read(MAX_SMALL_FILE + 1)
    except OSError:
        return None, "cannot be read"
    if len(raw) > MAX_SMALL_FILE:
        return None, "cannot be read"
    return loads_strict(raw)


def replace_file(where: Path, text: str, *, mode: int = 0o600, fsync: bool = False) -> None:
    """Replace the file at ``where`` with ``text`` (UTF-8) atomically: a reader sees the old
    file or the new one, never a part.

    The text is written to a new file of its own in the same folder (created with ``mode``,
    less the umask), then renamed over ``where``; two writers never share a temporary file.

    Args:
        where: the file (its folder must exist).
        text: its new content.
        mode: the new file's permissions.
        fsync: flush the new file to disk before the rename.

    Raises:
        OSError: the folder cannot be written (no temporary file is left behind).
    """
    tmp = where.with_name(f".{where.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, where)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
