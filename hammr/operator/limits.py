"""What a caller may send a server that holds a robot: sizes, shapes and one validator per kind.

Every front of the operator core (the console's HTTP API, the MCP server's tool arguments, the
operator's Unix socket) checks what it receives here, before anything else runs, so that bad
input is an :class:`~hammr.errors.InvalidInputError` with a sentence (413-like sizes an
:class:`~hammr.errors.InputTooLargeError`) and never reaches the robot or the audit log as a
fault of the backend. Nothing is coerced: a number where a name belongs is refused, not turned
into text.

Texts are refused when they hold control or format characters (a name with a line break or a
right-to-left override reads differently in a log than it is) or unpaired surrogates (they
cannot be written as UTF-8).
"""

from __future__ import annotations

import contextlib
import json
import math
import numbers
import re
import unicodedata
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from pydantic import ValidationError

from hammr.errors import InputTooLargeError, InvalidInputError
from hammr.language import MAX_COMMAND_LENGTH

__all__ = [
    "DIGEST_LENGTH",
    "MAX_BODY_BYTES",
    "MAX_COMMAND_LENGTH",
    "MAX_JSON_DEPTH",
    "MAX_LABEL_LENGTH",
    "MAX_LINE_BYTES",
    "MAX_MESSAGE_BYTES",
    "MAX_NAME_LENGTH",
    "MAX_REASON_LENGTH",
    "MAX_SEED",
    "MAX_VARIATION",
    "MIN_SPEED",
    "check_depth",
    "command",
    "digest",
    "edit_text",
    "input_error",
    "input_errors",
    "label",
    "name",
    "parse_json",
    "reason",
    "seed",
    "speed",
    "variation",
    "yaw",
]

MAX_BODY_BYTES = 16_384
"""Largest console request body, bytes (a larger one is refused with 413 unread)."""

MAX_LINE_BYTES = 16_384
"""Largest request line on the operator's socket, bytes."""

MAX_MESSAGE_BYTES = 262_144
"""Largest MCP message over streamable HTTP, bytes."""

MAX_JSON_DEPTH = 8
"""Deepest nesting of arrays and objects in a request (the deepest hammr takes is 2)."""

MAX_NAME_LENGTH = 200
"""Longest approver or operator name, characters (as :class:`~hammr.approval.Decision`)."""

MAX_REASON_LENGTH = 2_000
"""Longest reason of a rejection, characters."""

MAX_LABEL_LENGTH = 64
"""Longest task or camera name, characters."""

DIGEST_LENGTH = 64
"""A plan's or grounded plan's digest: SHA-256 as lower-case hex."""

MAX_SEED = 2**63 - 1
"""Largest episode seed (the simulator draws seeds of 63 bits)."""

MAX_VARIATION = 2**31 - 1
"""Largest task variation index a request may name (the backend checks its own range)."""

MIN_SPEED = 0.001
"""Slowest tool speed a caller may ask for, m/s (1 mm/s): a move or a speed cap slower than
this would keep the robot busy for hours on a few centimetres, so it is refused as bad input."""

_DIGEST = re.compile(r"[0-9a-f]{64}")
_REFUSED_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})


# ---------------------------------------------------------------------------- texts
def _text(value: object, what: str, limit: int) -> str:
    """``value`` stripped, if it is a non-empty string of at most ``limit`` characters with no
    control or format characters."""
    if not isinstance(value, str):
        raise InvalidInputError(f"{what} must be text, not {_kind(value)}.")
    if len(value) > limit:
        raise InvalidInputError(
            f"{what} is {len(value)} characters long; at most {limit} are accepted."
        )
    stripped = value.strip()
    if not stripped:
        raise InvalidInputError(f"{what} must not be empty.")
    for ch in stripped:
        if unicodedata.category(ch) in _REFUSED_CATEGORIES:
            raise InvalidInputError(
                f"{what} holds the control character U+{ord(ch):04X}; send plain text on one line."
            )
    return stripped


def name(value: object, what: str = "approver") -> str:
    """An approver's or operator's name (at most :data:`MAX_NAME_LENGTH` characters)."""
    return _text(value, what, MAX_NAME_LENGTH)


def command(value: object, what: str = "command") -> str:
    """A command in words (at most ``hammr.language.MAX_COMMAND_LENGTH`` characters)."""
    return _text(value, what, MAX_COMMAND_LENGTH)


def edit_text(value: object, what: str = "text") -> str:
    """An edit request in words (the same length as a command)."""
    return _text(value, what, MAX_COMMAND_LENGTH)


def reason(value: object, what: str = "reason") -> str:
    """The reason of a rejection (at most :data:`MAX_REASON_LENGTH` characters)."""
    return _text(value, what, MAX_REASON_LENGTH)


def label(value: object, what: str) -> str:
    """A task or camera name (at most :data:`MAX_LABEL_LENGTH` characters)."""
    return _text(value, what, MAX_LABEL_LENGTH)


def digest(value: object, what: str = "digest") -> str:
    """A digest: exactly 64 lower-case hex characters (never echoed back when it is not)."""
    if not isinstance(value, str):
        raise InvalidInputError(f"{what} must be a 64-character hex digest, not {_kind(value)}.")
    if _DIGEST.fullmatch(value) is None:
        raise InvalidInputError(
            f"{what} must be a digest: {DIGEST_LENGTH} lower-case hex characters as the server "
            f"returned it (got {len(value)} characters)."
        )
    return value


def _whole(value: object, what: str, top: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise InvalidInputError(f"{what} must be a whole number, not {_kind(value)}.")
    if not 0 <= value <= top:
        raise InvalidInputError(f"{what} must be a whole number from 0 to {top}.")
    return value


def seed(value: object, what: str = "seed") -> int:
    """An episode seed: a whole number from 0 to :data:`MAX_SEED`."""
    return _whole(value, what, MAX_SEED)


def variation(value: object, what: str = "variation") -> int:
    """A task variation index: a whole number from 0 to :data:`MAX_VARIATION`."""
    return _whole(value, what, MAX_VARIATION)


def _number(value: object, what: str, unit: str) -> float:
    if not isinstance(value, numbers.Real) or isinstance(value, bool | np.bool_):
        raise InvalidInputError(f"{what} must be a number of {unit}, not {_kind(value)}.")
    if not math.isfinite(value):
        raise InvalidInputError(f"{what} must be a finite number of {unit}, got {value!r}.")
    return float(value)


def speed(value: object, what: str = "speed", top: float | None = None) -> float:
    """A tool speed, m/s: a finite number from :data:`MIN_SPEED` to ``top`` (the robot's
    highest; ``None``: no upper bound here)."""
    given = _number(value, what, "m/s")
    if given < MIN_SPEED or (top is not None and given > top):
        upper = "" if top is None else f" to {top:g}"
        highest = "" if top is None else " (the robot's highest)"
        raise InvalidInputError(
            f"{what} must be from {MIN_SPEED:g}{upper} m/s{highest}, got {given!r}; a slower "
            "move would not end in reasonable time."
        )
    return given


def yaw(value: object, what: str = "yaw", yaw_range: tuple[float, float] | None = None) -> float:
    """A tool yaw, rad: a finite number inside ``yaw_range`` (the robot's; ``None``: the
    robot states none, and ``[-pi, pi]`` applies)."""
    given = _number(value, what, "radians")
    low, high = (-math.pi, math.pi) if yaw_range is None else map(float, yaw_range)
    if not low <= given <= high:
        raise InvalidInputError(
            f"{what} must be from {low:.4f} to {high:.4f} rad (the wrist's range), got {given!r}."
        )
    return given


def _kind(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true/false"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "text"
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, Sequence):
        return "a list"
    return type(value).__name__


# ----------------------------------------------------------------------------- JSON
def parse_json(raw: bytes, *, limit: int = MAX_BODY_BYTES, what: str = "The request") -> Any:
    """``raw`` as JSON data, refusing what a server must not take: more than ``limit`` bytes
    (:class:`InputTooLargeError`), nesting deeper than :data:`MAX_JSON_DEPTH`, text that is
    not UTF-8, a key given twice, NaN or an infinite number."""
    if len(raw) > limit:
        raise InputTooLargeError(f"{what} is too large: at most {limit} bytes are accepted.")
    _scan_depth(raw, what)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidInputError(f"{what} is not UTF-8 text.") from None
    try:
        return json.loads(
            text, object_pairs_hook=_no_twice, parse_constant=_no_constant, parse_float=_finite
        )
    except _Refused as exc:
        raise InvalidInputError(f"{what} {exc}.") from None
    except RecursionError:  # unreachable after the scan; kept so that it can never be a fault
        raise InvalidInputError(f"{what} is nested too deeply.") from None
    except ValueError as exc:
        raise InvalidInputError(f"{what} is not JSON: {str(exc)[:120]}.") from None


class _Refused(Exception):
    pass


def _no_twice(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _Refused(f"names {key[:40]!r} twice")
        out[key] = value
    return out


def _finite(token: str) -> float:
    value = float(token)
    if not math.isfinite(value):
        raise _Refused(f"holds the number {token[:40]}, too large for a float")
    return value


def _no_constant(token: str) -> Any:
    raise _Refused(f"holds {token}, which is not a JSON number")


def _scan_depth(raw: bytes, what: str) -> None:
    """Refuse nesting deeper than :data:`MAX_JSON_DEPTH` before parsing (no recursion)."""
    depth = 0
    in_string = escaped = False
    for byte in raw:
        if in_string:
            if escaped:
                escaped = False
            elif byte == 0x5C:  # backslash
                escaped = True
            elif byte == 0x22:  # quote
                in_string = False
        elif byte == 0x22:
            in_string = True
        elif byte in (0x5B, 0x7B):  # [ {
            depth += 1
            if depth > MAX_JSON_DEPTH:
                raise InvalidInputError(
                    f"{what} is nested too deeply: at most {MAX_JSON_DEPTH} levels are accepted."
                )
        elif byte in (0x5D, 0x7D):  # ] }
            depth -= 1


def check_depth(value: object, what: str = "The request") -> None:
    """Refuse parsed data nested deeper than :data:`MAX_JSON_DEPTH` (walked without
    recursion, stopping at the first level too deep)."""
    level: list[object] = [value]
    for _ in range(MAX_JSON_DEPTH + 1):
        nested: list[object] = []
        for item in level:
            if isinstance(item, Mapping):
                nested.extend(item.values())
            elif isinstance(item, list | tuple):
                nested.extend(item)
        if not nested:
            return
        level = nested
    raise InvalidInputError(
        f"{what} is nested too deeply: at most {MAX_JSON_DEPTH} levels are accepted."
    )


# ------------------------------------------------------------ hammr's own models
def input_error(exc: ValidationError) -> InvalidInputError:
    """A pydantic ValidationError of hammr's own models on caller input, as one sentence."""
    problems = []
    for error in exc.errors()[:4]:
        where = ".".join(str(part) for part in error.get("loc", ())) or "input"
        message = str(error.get("msg", "invalid")).removeprefix("Value error, ")
        problems.append(f"{where}: {message}")
    return InvalidInputError(f"Invalid {exc.title}: {'; '.join(problems)}.")


@contextlib.contextmanager
def input_errors() -> Iterator[None]:
    """Within: a pydantic ValidationError (hammr's models refusing caller input) is raised as
    :class:`InvalidInputError`."""
    try:
        yield
    except ValidationError as exc:
        raise input_error(exc) from None
