"""The mechanics every chained log shares: forms, hashes, HMACs, strict reading, small files."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest

from hammr.chain import (
    COMPACT_UTF8,
    GENESIS,
    MAX_DEPTH,
    SPACED_ASCII,
    load_file,
    loads_strict,
    log_key,
    mac_matches,
    replace_file,
    seal,
)
from hammr.errors import InvalidInputError

KEY = b"a key of at least sixteen bytes"
T = TypeVar("T")


def test_the_two_forms_are_the_texts_the_two_logs_have_always_written() -> None:
    entry = {"b": [1, 2.5], "a": "é", "c": None}
    assert COMPACT_UTF8.encode(entry) == '{"a":"é","b":[1,2.5],"c":null}'.encode()
    assert SPACED_ASCII.encode(entry) == b'{"a": "\\u00e9", "b": [1, 2.5], "c": null}'
    assert SPACED_ASCII.text(entry) == json.dumps(entry, sort_keys=True)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "\ud800"])
def test_a_value_a_line_cannot_hold_is_refused_when_encoded(value: object) -> None:
    with pytest.raises(ValueError):
        COMPACT_UTF8.encode({"x": value})


def test_a_seal_covers_everything_but_itself() -> None:
    line = seal({"seq": 1, "prev": GENESIS, "x": 1}, COMPACT_UTF8, KEY)
    assert line["hash"] == COMPACT_UTF8.hash(line)  # hash and mac left out of the hash
    assert mac_matches(KEY, line["hash"], line["mac"])
    assert not mac_matches(KEY + b"!", line["hash"], line["mac"])
    assert "mac" not in seal({"seq": 1}, COMPACT_UTF8, None)
    assert seal({"x": 1}, COMPACT_UTF8, None)["hash"] != seal({"x": 2}, COMPACT_UTF8, None)["hash"]


@pytest.mark.parametrize(
    ("raw", "said"),
    [
        (b'{"a": 1, "a": 2}', "twice"),
        (b'{"a": NaN}', "not a finite number"),
        (b'{"a": -Infinity}', "not a finite number"),
        (b'{"a": 1e999}', "not a finite number"),
        (b"[" * 100_000 + b"]" * 100_000, "nested deeper"),
        (b'{"a": "\xff"}', "UTF-8"),
        (b'{"a": 1', "not JSON"),
    ],
)
def test_strict_reading_says_what_is_wrong_and_never_raises(raw: bytes, said: str) -> None:
    value, problem = loads_strict(raw)
    assert value is None and said in (problem or "")


def test_a_key_comes_from_the_caller_or_the_environment_and_is_long_enough(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("HAMMR_TEST_KEY", raising=False)
    assert log_key(None, env="HAMMR_TEST_KEY") is None
    monkeypatch.setenv("HAMMR_TEST_KEY", KEY.decode())
    assert log_key(None, env="HAMMR_TEST_KEY") == KEY
    assert log_key(b"another key, also long", env="HAMMR_TEST_KEY") == b"another key, also long"
    with pytest.raises(InvalidInputError, match="16 bytes"):
        log_key("short")


def test_a_small_file_is_replaced_whole_or_not_at_all(tmp_path: Path) -> None:
    where = tmp_path / "head.json"
    replace_file(where, '{"records": 1}\n')
    assert where.stat().st_mode & 0o777 == 0o600
    assert load_file(where) == ({"records": 1}, None)
    with pytest.raises(UnicodeEncodeError):
        replace_file(where, "\ud800")  # fails while writing: the old file stands
    assert where.read_text() == '{"records": 1}\n'
    assert [p.name for p in tmp_path.iterdir()] == [where.name]  # no temporary left
    replace_file(where, "{}\n", mode=0o644)
    assert where.stat().st_mode & 0o777 == 0o644
    assert load_file(tmp_path / "missing.json") == (None, "cannot be read")


def _nested(depth: int) -> bytes:
    """A line ``depth`` levels deep, with brackets and an escaped quote inside its strings."""
    return b'{"a": ' * (depth - 2) + b'["[", "\\"", {"b": "]}"}]' + b"}" * (depth - 2)


def _within(frames: int, call: Callable[[], T]) -> T:
    """``call()`` made ``frames`` Python frames deeper than here."""
    return call() if frames == 0 else _within(frames - 1, call)


def test_a_line_is_read_to_a_fixed_depth_wherever_it_is_read_from() -> None:
    """The bound is hammr's, not what is left of Python's stack where the line is read (the
    bound leaves most of the stack to whoever reads)."""
    assert loads_strict(_nested(MAX_DEPTH))[1] is None  # brackets inside text do not count
    for frames in (0, 500):
        value, problem = _within(frames, lambda: loads_strict(_nested(MAX_DEPTH)))
        assert problem is None and value is not None
        value, problem = _within(frames, lambda: loads_strict(_nested(MAX_DEPTH + 1)))
        assert value is None and f"deeper than {MAX_DEPTH}" in (problem or "")
