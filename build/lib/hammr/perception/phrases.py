"""Prompts and phrases: ``"red cube . red sphere"`` -> the queries a detector answers.

A prompt is one or more phrases separated by periods (GroundingDINO's convention). Each phrase
names an object kind by a noun ("cube", "block", "sphere", "target", "button", "bin", ...) and
optionally a colour word from :mod:`hammr.colors`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hammr.errors import InvalidInputError
from hammr.perception.colors import normalize_color_word

__all__ = ["KINDS", "KIND_NOUNS", "Query", "parse_phrase", "parse_prompt"]

KINDS: tuple[str, ...] = ("cube", "sphere", "button", "zone", "rubbish", "tomato", "bin", "plate")
"""Object kinds the embedded detector knows."""

# multi-word nouns first: the first match (longest) wins.
KIND_NOUNS: tuple[tuple[str, str], ...] = (
    ("crumpled silver paper", "rubbish"),
    ("crumpled paper", "rubbish"),
    ("silver paper", "rubbish"),
    ("lift target", "zone"),
    ("lift zone", "zone"),
    ("target zone", "zone"),
    ("target plane", "plate"),
    ("target square", "plate"),
    ("trash can", "bin"),
    ("rubbish bin", "bin"),
    ("waste bin", "bin"),
    ("cube", "cube"),
    ("cubes", "cube"),
    ("block", "cube"),
    ("blocks", "cube"),
    ("sphere", "sphere"),
    ("spheres", "sphere"),
    ("ball", "sphere"),
    ("target", "sphere"),
    ("button", "button"),
    ("rubbish", "rubbish"),
    ("trash", "rubbish"),
    ("garbage", "rubbish"),
    ("paper", "rubbish"),
    ("tomato", "tomato"),
    ("tomatoes", "tomato"),
    ("bin", "bin"),
    ("plate", "plate"),
    ("plane", "plate"),
)


@dataclass(frozen=True)
class Query:
    """One phrase of a prompt, understood.

    Attributes:
        phrase: the phrase as normalised (lowercase, single spaces), e.g. ``"red cube"``.
        kind: object kind from :data:`KINDS`, or ``None`` for a noun the embedded detector does
            not know (an open-vocabulary detector may still find it).
        color: canonical colour name, or ``None`` when the phrase names none.
    """

    phrase: str
    kind: str | None
    color: str | None


def _normalise(text: str) -> str:
    return " ".join(text.strip().lower().split())


def parse_phrase(phrase: str) -> Query:
    """Understand one phrase such as ``"red cube"``, ``"button"`` or ``"lift target"``."""
    if not isinstance(phrase, str):
        raise InvalidInputError("A phrase must be a string such as 'red cube'.")
    text = _normalise(phrase.replace(".", " "))
    if not text:
        raise InvalidInputError("A phrase must not be empty; write e.g. 'red cube'.")
    kind: str | None = None
    rest = text
    for noun, k in KIND_NOUNS:
        m = re.search(rf"(?<![a-z]){re.escape(noun)}(?![a-z])", text)
        if m:
            kind = k
            rest = (text[: m.start()] + " " + text[m.end() :]).strip()
            break
    color: str | None = None
    for word in rest.split():
        c = normalize_color_word(word)
        if c is not None:
            color = c
            break
    if kind == "rubbish" and color is None and "silver" in text:
        color = "silver"
    return Query(phrase=text, kind=kind, color=color)


def parse_prompt(prompt: str) -> tuple[Query, ...]:
    """Split a prompt on periods into queries, in order: ``"red cube . red sphere"``."""
    if not isinstance(prompt, str):
        raise InvalidInputError("A prompt must be a string such as 'red cube . red sphere'.")
    parts = [p for p in (_normalise(s) for s in prompt.split(".")) if p]
    if not parts:
        raise InvalidInputError("The prompt names no object; write e.g. 'red cube . red sphere'.")
    return tuple(parse_phrase(p) for p in parts)
