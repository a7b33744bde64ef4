"""The anchor file every chained log keeps in the state folder, one kind a subfolder."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from hammr.anchor import AUDIT, JOURNAL, AnchorKind, log_name

KEY = b"a key of at least sixteen bytes"
HEAD = "ab" * 32


@pytest.mark.parametrize("kind", [AUDIT, JOURNAL], ids=["audit", "journal"])
def test_an_anchor_reads_back_as_written_and_is_private(tmp_path: Path, kind: AnchorKind) -> None:
    log = tmp_path / "log.jsonl"
    where = kind.path(log, create=True)
    assert where.parent.name == kind.folder and where.parent.stat().st_mode & 0o777 == 0o700
    for key in (KEY, None):
        made = kind.make(log, 7, HEAD, key)
        kind.write(where, made)
        assert where.stat().st_mode & 0o777 == 0o600
        assert kind.read(where) == (made, None)
        assert made.keyed == (key is not None) and made.name == str(log)
    assert kind.read(tmp_path / "none.json") == (None, None)


@pytest.mark.parametrize(
    ("kind", "field"),
    [(AUDIT, f) for f in ("name", "records", "head", "keyed")]
    + [(JOURNAL, f) for f in ("name", "records", "head")],  # keyed: whether it has a MAC
)
def test_every_field_is_covered_by_the_mac(kind: AnchorKind, field: str) -> None:
    made = kind.make("/tmp/log.jsonl", 7, HEAD, KEY)
    assert kind.signed_by(made, KEY) and not kind.signed_by(made, KEY + b"!")
    changed = {"name": "/tmp/other.jsonl", "records": 8, "head": "cd" * 32, "keyed": False}
    assert not kind.signed_by(dataclasses.replace(made, **{field: changed[field]}), KEY)


@pytest.mark.parametrize("kind", [AUDIT, JOURNAL], ids=["audit", "journal"])
@pytest.mark.parametrize(
    "forge",
    [
        lambda d: {**d, "records": -1},
        lambda d: {**d, "records": True},
        lambda d: {**d, "head": 5},
        lambda d: {**d, "mac": 5},
        lambda d: {**d, "more": 1},
        lambda d: {k: v for k, v in d.items() if k != "head"},
    ],
    ids=["negative", "a bool count", "a number head", "a number mac", "extra", "missing"],
)
def test_an_anchor_not_as_written_is_malformed(tmp_path: Path, kind: AnchorKind, forge) -> None:
    where = tmp_path / "anchor.json"
    kind.write(where, kind.make(tmp_path / "log.jsonl", 3, HEAD, KEY))
    where.write_text(json.dumps(forge(json.loads(where.read_text()))))
    anchor, problem = kind.read(where)
    assert anchor is None and "malformed" in (problem or "")
    where.write_text('{"records": 3, "records": 3}')
    assert "malformed" in (kind.read(where)[1] or "")


def test_the_two_kinds_never_share_a_file(tmp_path: Path) -> None:
    log = tmp_path / "log.jsonl"
    assert AUDIT.path(log).parent != JOURNAL.path(log).parent
    assert AUDIT.path(log).parent.parent == JOURNAL.path(log).parent.parent


def test_a_link_in_a_logs_place_does_not_lead_to_another_anchor(tmp_path: Path) -> None:
    target = tmp_path / "real" / "log.jsonl"
    target.parent.mkdir()
    target.write_text("")
    link = tmp_path / "log.jsonl"
    link.symlink_to(target)
    assert log_name(link) == str(link) and log_name(target) == str(target)
    assert AUDIT.path(link) != AUDIT.path(target) and JOURNAL.path(link) != JOURNAL.path(target)
