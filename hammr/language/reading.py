"""A command's words, each with its role, and the object phrases among them.

:func:`read_words` tags every token (colour, noun, verb, preposition, particle, courtesy, a
word of something hammr cannot do, or unknown) and groups object phrases ([count] [colour]
[adjectives] noun) into :class:`_Mention` values; multi-word units ("on top of", "trash can",
"turn on", "a pair of") are read first. Nothing here decides the task.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hammr.colors import COLOR_COMPOUNDS, COLOR_MODIFIERS, COLOR_NAMES, canonical_color
from hammr.errors import PlanningError
from hammr.language.spec import (
    CommandNotUnderstood,
    Reading,
)
from hammr.language.vocabulary import (
    CONJUNCTIONS,
    COURTESY,
    DETERMINERS,
    DIRECTIONS,
    DISCRIMINATING,
    GRASPABLE,
    NEGATIONS,
    NEUTRAL_ADJECTIVES,
    NOUN_COMPOUNDS,
    NOUNS,
    OF,
    ON,
    PARTICLES,
    PRONOUNS,
    SPATIAL,
    TO,
    UNKNOWN_COLOURS,
    UNSUPPORTED_ACTIONS,
    VERBS,
    number,
    supported,
)

__all__ = ["read_words"]


@dataclass
class _Mention:
    """One object phrase: tokens ``[start, end)``, its colours, noun kind and count."""

    start: int
    end: int
    kind: str | None  # None: a colour with no noun ("the red one")
    noun: str | None
    colors: list[str] = field(default_factory=list)
    count: float | None = None

    @property
    def color(self) -> str | None:
        return self.colors[0] if self.colors else None


@dataclass
class _Words:
    """A command's tokens, each with its role, and its object phrases."""

    text: str
    toks: list[str]
    roles: list[str]
    mentions: list[_Mention]

    def clause(self, i: int) -> str:
        """The words of the clause holding token ``i`` (clauses end at and / then / commas)."""
        start, end = i, i + 1
        while start > 0 and self.roles[start - 1] != "conj":
            start -= 1
        while end < len(self.toks) and self.roles[end] != "conj":
            end += 1
        return " ".join(t for t in self.toks[start:end] if t not in {",", ";"})


# ========================================================================== reading
def _tag(toks: list[str]) -> tuple[list[str], list[_Mention]]:
    """Roles of every token, and the object phrases (colour + noun) among them."""
    n = len(toks)
    roles = [""] * n
    values: list[str | None] = [None] * n
    i = 0
    while i < n:  # multi-word units first
        t = toks[i]
        nxt = toks[i + 1] if i + 1 < n else ""
        if (t, nxt) in COLOR_COMPOUNDS:
            roles[i] = roles[i + 1] = "color"
            values[i] = COLOR_COMPOUNDS[(t, nxt)]
            i += 2
            continue
        if t in COLOR_MODIFIERS and canonical_color(nxt) is not None:
            raise PlanningError(
                f"'{t} {nxt}' is not one of the 20 colours hammr knows; name one of: "
                f"{', '.join(COLOR_NAMES)}."
            )
        if (t, nxt) in NOUN_COMPOUNDS:
            roles[i] = roles[i + 1] = "noun"
            values[i] = NOUN_COMPOUNDS[(t, nxt)]
            i += 2
            continue
        if t in {"on", "onto", "to"} and toks[i + 1 : i + 4] == ["the", "top", "of"]:
            roles[i : i + 4] = ["on"] * 4
            i += 4
            continue
        if toks[i : i + 6] == ["one", "on", "top", "of", "the", "other"]:
            roles[i : i + 6] = ["pronoun"] * 6
            i += 6
            continue
        if t == "one" and nxt == "another":
            roles[i] = roles[i + 1] = "pronoun"
            i += 2
            continue
        if t in {"that", "which"} and nxt == "is" and i + 2 < n and canonical_color(toks[i + 2]):
            roles[i] = roles[i + 1] = "relative"  # "the button that is red"
            i += 2
            continue
        if t == "on" and toks[i + 1 : i + 3] == ["top", "of"]:
            roles[i : i + 3] = ["on"] * 3
            i += 3
            continue
        if t == "each" and nxt == "other":
            roles[i] = roles[i + 1] = "pronoun"
            i += 2
            continue
        if t == "a" and toks[i + 1 : i + 3] == ["pair", "of"]:
            roles[i : i + 3] = ["number"] * 3
            values[i] = "2"
            i += 3
            continue
        if t == "from" and (toks[i + 1 : i + 3] == ["the", "top"] or nxt == "above"):
            span = 3 if nxt == "the" else 2
            roles[i : i + span] = ["manner"] * span  # "press from the top": as planned
            i += span
            continue
        if t == "close" and nxt == "to":
            roles[i], roles[i + 1] = "near", "to"  # "close to": only reaching comes close
            i += 2
            continue
        if t == "goal" and nxt == "is":
            roles[i], roles[i + 1] = "courtesy", "courtesy"  # "the goal is to ..."
            i += 2
            continue
        if t == "let" and nxt == "go":
            roles[i], roles[i + 1] = "verb", "particle"
            i += 2
            continue
        if t in {"get", "getting"} and nxt == "rid":
            roles[i] = roles[i + 1] = "verb"
            values[i] = values[i + 1] = "rid"
            i += 2
            continue
        i += 1
    for i, t in enumerate(toks):
        if roles[i]:
            continue
        prev = toks[i - 1] if i else ""
        nxt = toks[i + 1] if i + 1 < len(toks) else ""
        roles[i], values[i] = _role(t, prev, nxt, i == 0 or roles[i - 1] == "conj")
    for i in range(len(toks) - 1):
        after = toks[i + 2] if i + 2 < len(toks) else ""
        if toks[i] in {"go", "come"} and (
            roles[i + 1] == "verb" or (toks[i + 1] == "and" and after in VERBS)
        ):
            roles[i] = "courtesy"  # "go push the button", "go and press it"
        if toks[i] == "to" and roles[i + 1] == "verb":
            roles[i] = "courtesy"  # "want you to put", "press the button to turn on"
        if (
            roles[i] == "noun"
            and roles[i + 1] == "noun"
            and values[i] in GRASPABLE
            and values[i + 1] in GRASPABLE
        ):
            roles[i] = "adjective"  # "the red toy block"
    mentions = _mentions(toks, roles, values)
    _light_verbs(toks, roles, mentions)
    for m in mentions:  # "a tall tower": describes the stack, chooses no object
        if m.kind == "structure" and m.start and roles[m.start - 1] == "discriminating":
            roles[m.start - 1] = "adjective"
    return roles, mentions


def _light_verbs(toks: list[str], roles: list[str], mentions: list[_Mention]) -> None:
    """ "turn" / "switch" act on a light only with "on" / "off" and a light or button in the
    same clause ("turn the green light on"); otherwise "turn" is a rotation."""
    for i, t in enumerate(toks):
        if roles[i] == "verb" and t in {"flip", "flick"}:
            if not any(m.kind == "button" for m in mentions):
                roles[i] = "unsupported"  # flipping an object, not a switch
            continue
        if roles[i] != "verb" or t not in {"turn", "switch", "turning", "switching", "turns"}:
            continue
        start, end = i, i + 1
        while start > 0 and roles[start - 1] != "conj":
            start -= 1
        while end < len(toks) and roles[end] != "conj":
            end += 1
        clause = set(toks[start:end])
        lit = any(start <= m.start < end and m.kind in {"light", "button"} for m in mentions)
        if not (lit and clause & {"on", "off"}):
            roles[i] = "unsupported"


_WORD_CLASSES: tuple[tuple[str, frozenset[str]], ...] = tuple(
    (role, frozenset(words))
    for role, words in (
        ("unsupported", UNSUPPORTED_ACTIONS),
        ("negation", NEGATIONS),
        ("on", ON),
        ("to", TO),
        ("particle", PARTICLES),
        ("of", OF),
        ("direction", DIRECTIONS),
        ("spatial", SPATIAL),
        ("discriminating", DISCRIMINATING),
        ("adjective", NEUTRAL_ADJECTIVES),
        ("determiner", DETERMINERS),
        ("pronoun", PRONOUNS),
        ("conj", CONJUNCTIONS),
        ("courtesy", COURTESY),
        ("quantifier", {"all", "both", "every", "any"}),
    )
)
"""The role of a word that is no noun, verb, number or colour: the first class holding it, in
this order ("to" before "particle": a word in both is read as "to")."""


def _role(t: str, prev: str, nxt: str, starts_clause: bool) -> tuple[str, str | None]:
    """The role of a single word, from the word and its neighbours."""
    nounish = prev in DETERMINERS or canonical_color(prev) is not None or prev in TO | ON | OF
    if t in {",", ";"}:
        return "conj", None
    if number(t) is not None and t != "one":
        return "number", t
    colour = canonical_color(t)
    if colour is not None:
        return "color", colour
    if t in UNKNOWN_COLOURS:
        return "unknown_colour", t
    if t == "hand" and not nounish:
        return "unsupported", t
    if t == "tip" and nounish:
        return "noun", "self"
    if t == "light" and nxt == "up":
        return "verb", t
    if t == "switch" and (nxt in {"on", "off"} or not nounish):
        return "verb", t
    if t in {"stack", "pile", "heap", "bin", "position", "hand"} and (
        not starts_clause and nounish
    ):
        return "noun", NOUNS.get(t, "self")
    if t in VERBS and (starts_clause or t not in NOUNS or not nounish):
        return "verb", t
    if t in NOUNS:
        return "noun", NOUNS[t]
    return next((role for role, words in _WORD_CLASSES if t in words), "unknown"), t


def _mentions(toks: list[str], roles: list[str], values: list[str | None]) -> list[_Mention]:
    """Object phrases: [count [of]] [determiners] [colours] [adjectives] noun; bare colours."""
    found: list[_Mention] = []
    used = [False] * len(toks)
    for j, role in enumerate(roles):
        if role != "noun" or (j and roles[j - 1] == "noun" and values[j - 1] is not None):
            continue
        if values[j] is None:  # second word of a compound
            continue
        end = j + (
            2 if j + 1 < len(toks) and roles[j + 1] == "noun" and values[j + 1] is None else 1
        )
        noun = " ".join(toks[j:end])
        m = _Mention(j, end, values[j], noun)
        k = j - 1
        while k >= 0 and not used[k]:
            r = roles[k]
            if r == "color" and values[k] is not None:
                m.colors.insert(0, values[k])  # type: ignore[arg-type]
            elif (
                r == "color"
                or r in {"adjective", "determiner"}
                or (r == "conj" and toks[k] == "and" and k > 0 and roles[k - 1] == "color")
                or (r == "of" and toks[k] == "of" and k > 0 and roles[k - 1] == "number")
            ):
                pass
            elif r == "number":
                if m.count is not None:  # two numbers ("stack 2 3 red blocks"): keep one out
                    break
                if values[k] is not None:
                    m.count = number(values[k])  # type: ignore[arg-type]
            else:
                break
            k -= 1
        m.start = k + 1
        for x in range(m.start, m.end):
            used[x] = True
        found.append(m)
    # a colour with no noun after it ("the red one", "the crimson thingy")
    for i, role in enumerate(roles):
        if role == "color" and not used[i] and values[i] is not None:
            end = i + (
                2 if i + 1 < len(toks) and roles[i + 1] == "color" and values[i + 1] is None else 1
            )
            found.append(_Mention(i, end, None, None, [values[i]]))  # type: ignore[list-item]
            for x in range(i, end):
                used[x] = True
    found.sort(key=lambda m: m.start)
    for k, m in enumerate(found):  # "the green one": the kind of the object named before
        if m.kind is not None:
            continue
        named = [p for p in found[:k] if p.kind in GRASPABLE | {"button", "sphere"}]
        if not named:
            continue
        if m.end < len(toks) and toks[m.end] == "one":
            m.kind, m.noun, m.end = named[-1].kind, named[-1].noun, m.end + 1
        elif m.start >= 2 and roles[m.start - 1] == "relative" and named[-1].end == m.start - 2:
            named[-1].colors += m.colors  # "the button that is red"
            named[-1].end = m.end
            m.kind = "merged"
        elif (m.end == len(toks) or roles[m.end] == "conj") and _after_on(roles, m.start):
            m.kind, m.noun = named[-1].kind, named[-1].noun  # "put the red block on the green"
    return [m for m in found if m.kind != "merged"]


def _after_on(roles: list[str], start: int) -> bool:
    k = start - 1
    while k >= 0 and roles[k] == "determiner":
        k -= 1
    return k >= 0 and roles[k] == "on"


def _kind_at(w: _Words, i: int) -> str | None:
    for m in w.mentions:
        if m.start <= i < m.end:
            return m.kind
    return NOUNS.get(w.toks[i])


def _next_mention_kind(w: _Words, i: int) -> str | None:
    for m in w.mentions:
        if m.start > i:
            return m.kind
    return None


def _reading(w: _Words) -> Reading:
    colours = [c for m in w.mentions for c in m.colors]
    counts = [m.count for m in w.mentions if m.count is not None]
    return Reading(
        colors=tuple(dict.fromkeys(colours)),
        kinds=frozenset(m.kind for m in w.mentions if m.kind and m.kind != "self"),
        count=int(counts[0]) if len(counts) == 1 and counts[0] == int(counts[0]) else None,
        unknown=tuple(t for t, r in zip(w.toks, w.roles, strict=True) if r == "unknown"),
    )


def _not_understood(w: _Words, detail: str) -> CommandNotUnderstood:
    return CommandNotUnderstood(f"Could not read {w.text!r}: {detail}. {supported()}", _reading(w))


def _verbs_of(w: _Words) -> list[int]:
    return [i for i, r in enumerate(w.roles) if r == "verb"]


def _in_mentions(w: _Words, i: int) -> bool:
    return any(m.start <= i < m.end for m in w.mentions)


def read_words(text: str, toks: list[str]) -> _Words:
    """The tagged words of ``text`` (tokens ``toks``)."""
    roles, mentions = _tag(toks)
    return _Words(text, toks, roles, mentions)
