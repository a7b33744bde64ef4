"""The words the rules know: numbers, object nouns, action verbs, negations; text checks.

Colour words live in :mod:`hammr.colors`, the one colour vocabulary of the library.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from hammr.colors import COLOR_COMPOUNDS, COLOR_MODIFIERS, COLOR_NAMES, COLOR_SYNONYMS
from hammr.errors import PlanningError

__all__ = ["MAX_COMMAND_LENGTH", "STACK_COUNTS", "check_text", "tokens"]

MAX_COMMAND_LENGTH = 300
"""Longest command or edit request accepted, characters."""

STACK_COUNTS = (2, 3, 4)
"""How many blocks a stack may have (the scene holds four of the target colour)."""

# ====================================================================== vocabulary
_NUMBER_WORDS = {
    "zero": 0,
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "eleven": 11,
    "twelve": 12,
    "fifteen": 15,
    "twenty": 20,
    "pair": 2,
}
_ORDINALS = {
    "first": 1,
    "second": 2,
    "third": 3,
    "fourth": 4,
    "fifth": 5,
    "sixth": 6,
    "seventh": 7,
    "eighth": 8,
    "ninth": 9,
    "tenth": 10,
}

_CUBE = {"block", "blocks", "cube", "cubes", "brick", "bricks"}
_SPHERE = {"sphere", "spheres", "ball", "balls", "orb", "orbs"}
_TARGET = {"target", "targets"}
_BUTTON = {"button", "buttons"}
_RUBBISH = {"rubbish", "trash", "garbage", "litter", "waste", "junk", "paper"}
_BIN = {"bin", "bins", "basket", "dustbin", "wastebasket", "trashcan", "can"}
_PLANE = {"plane", "platform", "pad", "square", "base"}

_REACH_VERBS = {"reach", "touch", "approach", "go", "move", "navigate", "head", "get", "point"}
_PUSH_VERBS = {
    "push",
    "press",
    "tap",
    "hit",
    "click",
    "poke",
    "depress",
    "activate",
    "trigger",
    "punch",
}
_PICK_VERBS = {
    "pick",
    "grab",
    "grasp",
    "take",
    "lift",
    "raise",
    "hold",
    "get",
    "fetch",
    "seize",
    "hoist",
    "collect",
    "elevate",
}
_PLACE_VERBS = {"put", "place", "drop", "move", "deposit", "set", "carry", "bring", "transfer"}
_DISPOSE_VERBS = {
    "throw",
    "toss",
    "dispose",
    "discard",
    "dump",
    "chuck",
    "bin",
    "clean",
    "tidy",
    "rid",
}
_STACK_VERBS = {"stack", "pile", "tower", "heap"}
_NEGATIONS = {"not", "don't", "dont", "never", "no", "without", "avoid", "nor", "can't", "cannot"}

_SUPPORTED = (
    "Supported: reach a coloured target sphere ('reach the red target'), push a coloured button "
    "('push the maroon button'), pick up a coloured block and lift it ('pick up the red block "
    "and lift it to the target'), put the rubbish in the bin ('put rubbish in bin'), and stack "
    "2-4 blocks of one colour ('stack 3 green blocks')."
)


# ========================================================================= commands
def check_text(text: object, what: str, error: type[Exception], hint: str = "") -> str:
    if not isinstance(text, str):
        raise error(f"The {what} must be text (str), not {type(text).__name__}.")
    stripped = text.strip()
    if not stripped:
        raise error(f"The {what} is empty. {hint or _SUPPORTED}")
    if len(stripped) > MAX_COMMAND_LENGTH:
        raise error(
            f"The {what} is {len(stripped)} characters long; at most {MAX_COMMAND_LENGTH} are "
            "accepted. Say one task in one sentence."
        )
    if any(not ch.isprintable() for ch in stripped):
        raise error(f"The {what} contains control characters; give plain text on one line.")
    return stripped


def tokens(text: str) -> list[str]:
    text = text.lower().replace("\u2019", "'").replace("-", " ").replace("_", " ")
    return re.findall(r"[a-z]+(?:'[a-z]+)?|\d+(?:\.\d+)?", text)


def _find_colors(tokens: Sequence[str]) -> list[str]:
    """Canonical colour names in order of appearance; refuses modifiers it cannot resolve."""
    found: list[str] = []
    i = 0
    while i < len(tokens):
        if i + 1 < len(tokens) and (tokens[i], tokens[i + 1]) in COLOR_COMPOUNDS:
            found.append(COLOR_COMPOUNDS[(tokens[i], tokens[i + 1])])
            i += 2
            continue
        word = tokens[i]
        name = COLOR_SYNONYMS.get(word, word)
        if name in COLOR_NAMES:
            found.append(name)
        elif word in COLOR_MODIFIERS and i + 1 < len(tokens):
            nxt = COLOR_SYNONYMS.get(tokens[i + 1], tokens[i + 1])
            if nxt in COLOR_NAMES:
                raise PlanningError(
                    f"'{word} {tokens[i + 1]}' is not one of the 20 colours hammr knows; "
                    f"name one of: {', '.join(COLOR_NAMES)}."
                )
        i += 1
    return found


_STACK_PLACES = _PLANE | _TARGET | {"area", "zone", "goal"}
"""Nouns that, in a stacking command, name where the stack goes (the target plane)."""
_PLANE_COLOUR_WORDS = {"light", "pale", "bright", "green", "lime"}
"""Words that may describe the (light green) target plane's colour."""


def _strip_plane_colour(tokens: list[str]) -> list[str]:
    """Drop the colour of the stack's (light green) target plane, so it is not the blocks'.

    In a stacking command "the green target", "the light green plane" or "the green target
    plane" name the destination; only green / lime (with light, pale or bright) is the
    plane's colour, so another colour there ("the blue target") is still read as a colour
    and a command naming it is refused as naming several. A place noun directly followed by
    a block noun ("target blocks") describes the blocks, not the place.
    """
    out = list(tokens)
    for i in range(len(out)):
        if out[i] not in _STACK_PLACES:
            continue
        if i + 1 < len(out) and out[i + 1] in _CUBE:
            continue
        j = i - 1
        while j >= 0 and out[j] in _PLANE_COLOUR_WORDS | _STACK_PLACES:
            if out[j] in _PLANE_COLOUR_WORDS:
                out[j] = "_"
            j -= 1
    return out


def _mentions_bin(tokens: Sequence[str]) -> bool:
    """Whether a bin is named ("can" counts only as "trash can" / "garbage can")."""
    for i, tok in enumerate(tokens):
        if tok in _BIN and (tok != "can" or (i > 0 and tokens[i - 1] in _RUBBISH)):
            return True
    return False


def _numbers(tokens: Sequence[str]) -> list[float]:
    values: list[float] = []
    for i, tok in enumerate(tokens):
        if re.fullmatch(r"\d+(?:\.\d+)?", tok):
            values.append(float(tok))
        elif tok in _NUMBER_WORDS and tok != "one":
            if tok == "pair" and not (i > 0 and tokens[i - 1] == "a"):
                continue
            values.append(float(_NUMBER_WORDS[tok]))
    return values
