"""Prompt parsing: phrases, kinds, colours, order."""

from __future__ import annotations

import pytest

from hammr.errors import InvalidInputError
from hammr.perception.phrases import parse_phrase, parse_prompt


@pytest.mark.parametrize(
    ("phrase", "kind", "color"),
    [
        ("red cube", "cube", "red"),
        ("Maroon  Block", "cube", "maroon"),
        ("azure target", "sphere", "azure"),
        ("green sphere", "sphere", "green"),
        ("button", "button", None),
        ("teal button", "button", "teal"),
        ("lift target", "zone", None),
        ("rubbish", "rubbish", None),
        ("crumpled silver paper", "rubbish", "silver"),
        ("tomato", "tomato", None),
        ("bin", "bin", None),
        ("target plane", "plate", None),
        ("green plate", "plate", "green"),
        ("grey cube", "cube", "gray"),
        ("teapot", None, None),
    ],
)
def test_phrases(phrase: str, kind: str | None, color: str | None) -> None:
    q = parse_phrase(phrase)
    assert (q.kind, q.color) == (kind, color)


def test_compound_prompt_keeps_order() -> None:
    qs = parse_prompt("red cube . red sphere .")
    assert [q.phrase for q in qs] == ["red cube", "red sphere"]
    assert [q.kind for q in qs] == ["cube", "sphere"]


@pytest.mark.parametrize("bad", ["", " . . ", 3])
def test_empty_or_non_string_prompt_raises(bad: object) -> None:
    with pytest.raises(InvalidInputError):
        parse_prompt(bad)  # type: ignore[arg-type]
