"""The one colour vocabulary of hammr: the 20 RLBench colours and the words people use for them.

Shared by the planner's language rules, the simulated tasks and the perception colour check:
:data:`COLORS` (name -> nominal linear RGB in [0, 1]), :data:`COLOR_SYNONYMS` (other words for
a colour), :data:`COLOR_COMPOUNDS` (two-word names such as "dark red") and
:func:`canonical_color`. Nominal colours are vocabulary, not a measurement: how a colour looks
under a scene's lighting is the perception's business.
"""

from __future__ import annotations

__all__ = [
    "COLORS",
    "COLOR_COMPOUNDS",
    "COLOR_MODIFIERS",
    "COLOR_NAMES",
    "COLOR_SYNONYMS",
    "canonical_color",
]

COLORS: dict[str, tuple[float, float, float]] = {
    "red": (1.0, 0.0, 0.0),
    "maroon": (0.5, 0.0, 0.0),
    "lime": (0.0, 1.0, 0.0),
    "green": (0.0, 0.5, 0.0),
    "blue": (0.0, 0.0, 1.0),
    "navy": (0.0, 0.0, 0.5),
    "yellow": (1.0, 1.0, 0.0),
    "cyan": (0.0, 1.0, 1.0),
    "magenta": (1.0, 0.0, 1.0),
    "silver": (0.75, 0.75, 0.75),
    "gray": (0.5, 0.5, 0.5),
    "orange": (1.0, 0.5, 0.0),
    "olive": (0.5, 0.5, 0.0),
    "purple": (0.5, 0.0, 0.5),
    "teal": (0.0, 0.5, 0.5),
    "azure": (0.0, 0.5, 1.0),
    "violet": (0.5, 0.0, 1.0),
    "rose": (1.0, 0.0, 0.5),
    "black": (0.0, 0.0, 0.0),
    "white": (1.0, 1.0, 1.0),
}
"""RLBench's colour list, in RLBench's order (variation ``i`` uses ``COLOR_NAMES[i]``)."""

COLOR_NAMES: tuple[str, ...] = tuple(COLORS)

COLOR_SYNONYMS: dict[str, str] = {
    "grey": "gray",
    "crimson": "red",
    "scarlet": "red",
    "burgundy": "maroon",
    "aqua": "cyan",
    "fuchsia": "magenta",
    "pink": "rose",
}
"""One-word synonyms of a colour name (word -> canonical name)."""

COLOR_COMPOUNDS: dict[tuple[str, str], str] = {
    ("dark", "red"): "maroon",
    ("dark", "blue"): "navy",
    ("navy", "blue"): "navy",
    ("dark", "green"): "green",
    ("light", "green"): "lime",
    ("bright", "green"): "lime",
    ("lime", "green"): "lime",
    ("olive", "green"): "olive",
    ("sky", "blue"): "azure",
    ("light", "blue"): "azure",
    ("light", "gray"): "silver",
    ("light", "grey"): "silver",
    ("hot", "pink"): "rose",
}
"""Two-word colour names (first word, second word) -> canonical name."""

COLOR_MODIFIERS: frozenset[str] = frozenset(
    {"dark", "light", "bright", "pale", "deep", "pastel", "neon", "sky", "hot"}
)
"""Words that change a colour; with a colour they are a name only as in :data:`COLOR_COMPOUNDS`."""


def canonical_color(word: str) -> str | None:
    """The canonical colour name of one word (``"grey"`` -> ``"gray"``), or ``None``."""
    w = word.strip().lower()
    w = COLOR_SYNONYMS.get(w, w)
    return w if w in COLORS else None
