"""A reworded step justification: the one text of a plan the templates did not write.

A Planner may have a language model reword the templates' justifications
(``llm_justifications``), and a plan read from JSON may carry any text there, so what may
stand instead of the template's reason is held to one rule, the same wherever it is met (the
model's reply, the Planner, the approval gate's :func:`hammr.approval.derive`): one line of
printable text without surrounding spaces, at most :data:`MAX_WORDING` characters, with no
numbers (the parameter table shows the values; the wording only says why, so it cannot state
a value other than the one that runs), naming every parameter its step uses.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["MAX_WORDING", "wording_problem"]

MAX_WORDING = 240
"""Longest reworded justification, characters."""


def wording_problem(text: object, parameters: Iterable[str]) -> str | None:
    """Why ``text`` may not stand as the justification of a step that uses ``parameters``, in
    words ("states numbers ..."), or ``None`` when it may."""
    if type(text) is not str or not text.strip():
        return "is not text"
    if len(text) > MAX_WORDING:
        return f"is {len(text)} characters long (at most {MAX_WORDING})"
    if text != text.strip() or not text.isprintable():
        return "is not one line of printable text without surrounding spaces"
    if any(ch.isdigit() for ch in text):
        return "states numbers (the parameter table shows the values; the wording only says why)"
    lowered = text.lower()
    missing = [p for p in parameters if p not in lowered and p.replace("_", " ") not in lowered]
    if missing:
        return f"does not name the parameters it uses ({', '.join(missing)})"
    return None
