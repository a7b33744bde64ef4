"""Commands in words -> a :class:`~hammr.language.spec.TaskSpec` by rules, every word used.

:func:`parse_command` reads the object phrases of a command (colour, noun, count), its action
words, prepositions and particles, decides the one task they describe, and then checks that
every word was used by that task. It never guesses and never drops a part:

- a part that names something hammr cannot do (a rotation, a tool, a drawer, a direction, a
  spatial relation, a colour outside the 20, an object chosen by size or position, a second
  destination) is refused with a :class:`~hammr.errors.PlanningError` that quotes it;
- words the rules do not know raise :class:`~hammr.language.spec.CommandNotUnderstood`
  carrying a :class:`~hammr.language.spec.Reading` of what was understood, so that a
  language model, if one is configured, may choose among the plans the rules can build that
  agree with it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from hammr.colors import COLOR_COMPOUNDS, COLOR_MODIFIERS, COLOR_NAMES, canonical_color
from hammr.errors import PlanningError
from hammr.language.spec import (
    CommandNotUnderstood,
    Reading,
    TaskSpec,
    canonical_spec,
    object_phrase,
)
from hammr.language.vocabulary import (
    _SUPPORTED,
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
    REPEATS,
    SPATIAL,
    STACK_COUNTS,
    TO,
    UNKNOWN_COLOURS,
    UNSUPPORTED_ACTIONS,
    VERBS,
    check_text,
    number,
    tokens,
)
from hammr.plan import Category

__all__ = ["parse_command"]

C = Category
_COUNTS_TEXT = "2, 3 or 4"
_SELF_TOOLS = {"use", "using", "with"}
"""Words of tool use that are fine when the tool is the robot's own gripper."""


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
    if t in UNSUPPORTED_ACTIONS:
        return "unsupported", t
    if t in NEGATIONS:
        return "negation", t
    if t in ON:
        return "on", t
    if t in PARTICLES and t not in TO:
        return "particle", t
    if t in TO:
        return "to", t
    if t in OF:
        return "of", t
    if t in DIRECTIONS:
        return "direction", t
    if t in SPATIAL:
        return "spatial", t
    if t in DISCRIMINATING:
        return "discriminating", t
    if t in NEUTRAL_ADJECTIVES:
        return "adjective", t
    if t in DETERMINERS:
        return "determiner", t
    if t in PRONOUNS:
        return "pronoun", t
    if t in CONJUNCTIONS:
        return "conj", t
    if t in COURTESY:
        return "courtesy", t
    if t in {"all", "both", "every", "any"}:
        return "quantifier", t
    return "unknown", t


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


# ========================================================================= refusals
def _refuse_unsupported(w: _Words) -> None:
    """Refuse, naming the part, anything hammr knows it cannot do."""
    for i, role in enumerate(w.roles):
        t = w.toks[i]
        if role == "unknown_colour":
            raise PlanningError(
                f"{t} is not a colour hammr knows ({w.text!r}); name one of: "
                f"{', '.join(COLOR_NAMES)}."
            )
        if role == "unsupported":
            if t in _SELF_TOOLS and _next_mention_kind(w, i) in {"self", "button"}:
                continue  # "use the gripper", "use the button to turn on the light"
            what = UNSUPPORTED_ACTIONS.get(t, "that")
            raise PlanningError(
                f"hammr cannot do '{w.clause(i)}' in {w.text!r} ({what} is not among its "
                f"tasks); it plans a command only when it can do every part of it. {_SUPPORTED}"
            )
        kind = _kind_at(w, i) if role == "noun" else None
        if kind in {"tool", "unsupported", "tomato"}:
            reason = {
                "tool": "hammr uses no tools but its own gripper",
                "unsupported": f"hammr has no task with a {t}",
                "tomato": "the tomatoes stay where they are; only the rubbish goes in the bin",
            }[kind]
            raise PlanningError(
                f"Cannot plan '{w.clause(i)}' in {w.text!r}: {reason}. {_SUPPORTED}"
            )
        if role in {"direction", "spatial"}:
            raise PlanningError(
                f"hammr cannot do '{w.clause(i)}' in {w.text!r}: its tasks take no direction "
                f"or placement beside other objects ('{t}'). {_SUPPORTED}"
            )
        if role == "discriminating" and _next_mention_kind(w, i) != "structure":
            raise PlanningError(
                f"hammr tells objects apart by colour only, not by '{t}' ({w.text!r}); name the "
                f"object's colour, one of: {', '.join(COLOR_NAMES)}."
            )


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


# ========================================================================= commands
def parse_command(text: object) -> TaskSpec:
    """Read a command into a :class:`TaskSpec` by rules, using every word of it.

    Raises:
        CommandNotUnderstood: some words are not in the rules' vocabulary (the error's
            ``reading`` says what was understood).
        PlanningError: the command is empty, too long or not text; or it is ambiguous
            (several tasks or colours), negated, lacks its colour or count, names an object
            only by size or position, or asks for something hammr cannot do (the part is
            quoted). The message says what was not understood and what is supported.
    """
    command = check_text(text, "command", PlanningError)
    toks = tokens(command)
    joined = " ".join(toks)
    if set(toks) & NEGATIONS or " do not " in f" {joined} ":
        raise PlanningError(
            f"Negated commands are not supported ({command!r}): say only what the robot should "
            f"do. {_SUPPORTED}"
        )
    repeated = set(toks) & REPEATS
    if repeated:
        raise PlanningError(
            f"Repeating an action ({', '.join(sorted(repeated))}) is not supported: give one "
            f"task, once. {_SUPPORTED}"
        )
    roles, mentions = _tag(toks)
    w = _Words(command, toks, roles, mentions)
    _refuse_unsupported(w)
    category = _category(w)
    spec, used = _BUILDERS[category](w)
    _account(w, category, used)
    return canonical_spec(spec)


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
    return CommandNotUnderstood(f"Could not read {w.text!r}: {detail}. {_SUPPORTED}", _reading(w))


def _category(w: _Words) -> Category:
    """The one task the object phrases and action words describe."""
    kinds = [m.kind for m in w.mentions if m.kind not in {None, "self", "table", "structure"}]
    verbs = {w.toks[i] for i, r in enumerate(w.roles) if r == "verb"}
    graspable = [k for k in kinds if k in GRASPABLE]
    claimed: list[Category] = []
    if "rubbish" in kinds:
        claimed.append(C.PICK_AND_PLACE)
    if "button" in kinds or "light" in kinds:
        claimed.append(C.PUSH)
    if graspable:
        stacking = bool(verbs & {"stack", "pile", "heap", "build", "arrange"}) or any(
            m.kind == "structure" for m in w.mentions
        )
        if len(graspable) >= 2:
            claimed.append(C.PLACE_ON)
        elif stacking or "each other" in " ".join(w.toks):
            claimed.append(C.STACK)
        elif C.PICK_AND_PLACE not in claimed:
            claimed.append(C.PICK_AND_LIFT)
    coloured_zone = any(m.kind == "zone" and m.colors for m in w.mentions)
    if "sphere" in kinds or (
        ("target" in kinds or coloured_zone) and not graspable and "rubbish" not in kinds
    ):
        claimed.append(C.REACH)
    stack_words = verbs & {"stack", "pile", "heap", "build"} or any(
        m.kind == "structure" for m in w.mentions
    )
    if stack_words and not graspable and ("sphere" in kinds or "button" in kinds):
        raise PlanningError(f"Only blocks can be stacked ({w.text!r}). {_SUPPORTED}")
    if not claimed:
        if "bin" in kinds:
            raise PlanningError(
                "Only the rubbish goes into the bin; say 'put the rubbish in the bin'. "
                + _SUPPORTED
            )
        if "unknown" in w.roles or any(m.kind is None for m in w.mentions):
            unknown = [t for t, r in zip(w.toks, w.roles, strict=True) if r == "unknown"]
            words = f" (hammr does not know {', '.join(map(repr, unknown))})" if unknown else ""
            raise _not_understood(w, f"it names no object hammr knows{words}")
        raise CommandNotUnderstood(
            f"Could not tell which task {w.text!r} asks for: it names no object hammr knows "
            f"(block, cube, sphere, ball, target, button, rubbish, bin). {_SUPPORTED}",
            _reading(w),
        )
    if len(claimed) > 1:
        if C.PICK_AND_PLACE in claimed and graspable:
            raise PlanningError(
                f"Only the rubbish goes into the bin ({w.text!r}); blocks and spheres do not. "
                f"{_SUPPORTED}"
            )
        names = " and ".join(c.value for c in claimed)
        raise PlanningError(
            f"The command {w.text!r} is ambiguous: it reads as several tasks ({names}). Give one "
            f"task per command. {_SUPPORTED}"
        )
    return claimed[0]


# ---------------------------------------------------------------------- builders
def _verbs_of(w: _Words) -> list[int]:
    return [i for i, r in enumerate(w.roles) if r == "verb"]


def _has_verb(w: _Words, category: Category) -> bool:
    return any(category.value in VERBS.get(w.toks[i], ()) for i in _verbs_of(w))


def _placing(w: _Words) -> bool:
    """Whether an action word puts something somewhere (put, place, set, move, ...)."""
    return bool({w.toks[i] for i in _verbs_of(w)} & _PLACING)


def _grasping(w: _Words) -> bool:
    """Whether an action word asks for a grasp (pick up, lift, hold; not get / move)."""
    return any(
        C.PICK_AND_LIFT.value in VERBS[w.toks[i]] and C.REACH.value not in VERBS[w.toks[i]]
        for i in _verbs_of(w)
    )


def _no_verb(w: _Words, noun: str) -> CommandNotUnderstood:
    return CommandNotUnderstood(
        f"Could not tell what to do with the {noun} in {w.text!r}: no action word hammr "
        f"knows. {_SUPPORTED}",
        _reading(w),
    )


def _colour_of(w: _Words, m: _Mention, noun: str) -> str:
    colours = list(dict.fromkeys(m.colors))
    if len(colours) > 1:
        raise PlanningError(
            f"The command {w.text!r} names several colours ({', '.join(colours)}); name only "
            f"the colour of the object to act on. {_SUPPORTED}"
        )
    if not colours:
        raise PlanningError(
            f"The command {w.text!r} does not say which {noun}: the scene holds several, so "
            f"name its colour, one of: {', '.join(COLOR_NAMES)}."
        )
    return colours[0]


def _of_kind(w: _Words, kinds: set[str]) -> list[_Mention]:
    return [m for m in w.mentions if m.kind in kinds]


def _span(m: _Mention) -> set[int]:
    return set(range(m.start, m.end))


def _several_colours(w: _Words, colours: Sequence[str]) -> PlanningError:
    return PlanningError(
        f"The command {w.text!r} names several colours ({', '.join(colours)}); name only the "
        f"colour of the object to act on. {_SUPPORTED}"
    )


def _no_count(w: _Words) -> None:
    for m in w.mentions:
        if m.count is not None:
            raise PlanningError(
                f"Numbers are only read as the block count of a stack ({w.text!r}); to change "
                "heights or depths, edit the plan after it is made. " + _SUPPORTED
            )
    if "number" in w.roles:
        raise PlanningError(
            f"Numbers are only read as the block count of a stack ({w.text!r}); to change "
            "heights or depths, edit the plan after it is made. " + _SUPPORTED
        )


def _one_object(w: _Words) -> None:
    if "quantifier" in w.roles:
        raise PlanningError(f"Act on one object per command ({w.text!r}). {_SUPPORTED}")


def _reach(w: _Words) -> tuple[TaskSpec, set[int]]:
    if _grasping(w):
        raise PlanningError(
            f"Target spheres are only reached, not grasped ({w.text!r}); say 'reach the red "
            f"target'. {_SUPPORTED}"
        )
    targets = _of_kind(w, {"sphere", "target"}) + [m for m in _of_kind(w, {"zone"}) if m.colors]
    places = [m for m in _of_kind(w, {"zone"}) if not m.colors]  # "the location of"
    if len(targets) == 2 and places:
        raise PlanningError(f"Reach one target per command ({w.text!r}). {_SUPPORTED}")
    targets.sort(key=lambda m: m.start)
    colours = list(dict.fromkeys(c for m in targets for c in m.colors))
    if len(targets) > 1 and len(colours) > 1:
        raise _several_colours(w, colours)
    if len(targets) > 1:
        raise PlanningError(f"Reach one target per command ({w.text!r}). {_SUPPORTED}")
    colour = _colour_of(w, targets[0], "target")
    _no_count(w)
    own = bool(_of_kind(w, {"self"}))  # "put the gripper on the red target"
    if not _has_verb(w, C.REACH) and not (own and _placing(w)):
        raise _no_verb(w, "target")
    spec = TaskSpec(category=C.REACH, color=colour, objects=(f"{colour} sphere",))
    used = _span(targets[0])
    for m in places:
        used |= _span(m)
    if own:
        used |= {i for i in _verbs_of(w) if w.toks[i] in _PLACING}
        used |= {i for i, r in enumerate(w.roles) if r == "on"}
    return spec, used


def _push(w: _Words) -> tuple[TaskSpec, set[int]]:
    if _grasping(w):
        raise PlanningError(f"A button is pressed, not picked up ({w.text!r}). {_SUPPORTED}")
    buttons = _of_kind(w, {"button"})
    lights = _of_kind(w, {"light"})
    bases = [m for m in _of_kind(w, {"plane"}) if m.noun == "base"]
    if len(buttons) == 1 and len(bases) == 1 and bases[0].start > buttons[0].start:
        # "the button with the maroon base": the base's colour is the button's
        if buttons[0].colors and bases[0].colors:
            raise _several_colours(w, [*buttons[0].colors, *bases[0].colors])
        buttons[0].colors = list(bases[0].colors)
        buttons[0].end = max(buttons[0].end, bases[0].end)
        between = {w.toks[i] for i in range(buttons[0].end, bases[0].start)}
        if not between <= {"with", "the", "a", "its", "that", "has"}:
            raise PlanningError(f"Which button does {w.text!r} mean? {_SUPPORTED}")
    if len(lights) > 1:
        raise PlanningError(f"Switch one light per command ({w.text!r}). {_SUPPORTED}")
    button_colours = list(dict.fromkeys(c for m in buttons for c in m.colors))
    if len(buttons) > 1 or len(button_colours) > 1:
        if len(button_colours) > 1:
            raise _several_colours(w, button_colours)
        raise PlanningError(f"Press one button per command ({w.text!r}). {_SUPPORTED}")
    light_verb = any(VERBS.get(w.toks[i]) == frozenset({"light"}) for i in _verbs_of(w))
    if not _has_verb(w, C.PUSH) and not light_verb:
        raise _no_verb(w, "button")
    if not buttons and not light_verb:
        raise PlanningError(
            f"A light is switched by pressing its button ({w.text!r}): say 'press the button "
            f"to turn on the light'. {_SUPPORTED}"
        )
    _no_count(w)
    colour = button_colours[0] if button_colours else None
    used: set[int] = set()
    for m in (*buttons, *lights):
        used |= _span(m)
    spec = TaskSpec(
        category=C.PUSH, color=colour, objects=(object_phrase("button", "button", colour),)
    )
    return spec, used


def _pick_and_lift(w: _Words) -> tuple[TaskSpec, set[int]]:
    objects = _of_kind(w, set(GRASPABLE))
    obj = objects[0]
    if _has_verb(w, C.PUSH) or (_has_verb(w, C.REACH) and not _has_verb(w, C.PICK_AND_LIFT)):
        raise PlanningError(
            f"Blocks can be picked up and lifted, put on another block or stacked, nothing else "
            f"({w.text!r}). {_SUPPORTED}"
        )
    zones = _of_kind(w, {"zone", "target"})
    plane = _of_kind(w, {"plane", "bin"})
    if plane:
        if plane[0].kind == "bin":
            raise PlanningError(
                f"Only the rubbish goes into the bin, not a block ({w.text!r}). {_SUPPORTED}"
            )
        raise PlanningError(
            f"One block is not a stack ({w.text!r}): say 'stack 2 {obj.color or 'red'} blocks' "
            f"for a stack on the target plane, or name the block to put it on. {_SUPPORTED}"
        )
    colours = list(dict.fromkeys([*obj.colors, *(c for z in zones for c in z.colors)]))
    if len(colours) > 1:
        raise _several_colours(w, colours)
    if zones and zones[0].colors:
        raise PlanningError(
            f"The lift target has no colour ({w.text!r}); name the colour of the block: 'pick "
            f"up the red block and lift it to the target'. {_SUPPORTED}"
        )
    _no_count(w)
    _one_object(w)
    noun = "block" if obj.kind == "cube" else obj.noun or "object"
    colour = _colour_of(w, obj, noun)
    if not _has_verb(w, C.PICK_AND_LIFT):
        raise _no_verb(w, noun)
    moves = {"move", "bring", "carry", "transfer", "get"}
    if not zones and all(w.toks[i] in moves for i in _verbs_of(w)):
        raise PlanningError(f"Say where the {noun} goes ({w.text!r}). {_SUPPORTED}")
    used = _span(obj)
    for z in zones:
        used |= _span(z)
    phrase = object_phrase(obj.kind or "cube", obj.noun or "cube", colour)
    spec = TaskSpec(
        category=C.PICK_AND_LIFT, color=colour, objects=(phrase,), destination="lift target"
    )
    return spec, used


_PLACING = frozenset(
    {
        "put",
        "place",
        "set",
        "drop",
        "deposit",
        "lay",
        "rest",
        "position",
        "move",
        "stack",
        "pile",
        "heap",
        "transfer",
        "carry",
        "bring",
        "balance",
        "putting",
        "placing",
        "setting",
        "stacking",
    }
)
"""Action words that put an object somewhere (not those that only pick it up)."""


def _place_on(w: _Words) -> tuple[TaskSpec, set[int]]:
    objects = _of_kind(w, set(GRASPABLE))
    if len(objects) > 2:
        raise PlanningError(
            f"Put one block on one other block per command ({w.text!r}). {_SUPPORTED}"
        )
    first, second = objects
    between = [w.roles[i] for i in range(first.end, second.start)]
    over = {w.toks[i] for i in range(first.end, second.start)} & {"over", "above"}
    if "on" not in between and not (over and _placing(w)):
        if set(between) & {"to"}:
            raise PlanningError(
                f"Say 'on' to put one block on another ({w.text!r}): e.g. 'put the "
                f"{first.color or 'red'} block on the {second.color or 'green'} block'. "
                f"{_SUPPORTED}"
            )
        colours = list(dict.fromkeys([*first.colors, *second.colors]))
        if len(colours) > 1:
            raise _several_colours(w, colours)
        raise PlanningError(f"Act on one object per command ({w.text!r}). {_SUPPORTED}")
    if second.count is not None or first.count is not None:
        raise PlanningError(
            f"Put one block on one other block ({w.text!r}); to stack several blocks of one "
            f"colour say 'stack 3 red blocks'. {_SUPPORTED}"
        )
    _no_count(w)
    _one_object(w)
    noun = "block" if first.kind == "cube" else first.noun or "object"
    colour = _colour_of(w, first, noun)
    dest_noun = "block" if second.kind == "cube" else second.noun or "object"
    if len(set(second.colors)) > 1:
        raise _several_colours(w, list(dict.fromkeys(second.colors)))
    if not second.colors:
        raise PlanningError(
            f"The command {w.text!r} does not say which {dest_noun} to put the {colour} "
            f"{noun} on: name its colour, one of: {', '.join(COLOR_NAMES)}."
        )
    if second.colors[0] == colour:
        raise PlanningError(
            f"The {noun} and the {dest_noun} it goes on are both {colour} ({w.text!r}); name "
            f"two colours, or say 'stack 2 {colour} blocks'. {_SUPPORTED}"
        )
    if not _has_verb(w, C.PLACE_ON):
        raise _no_verb(w, noun)
    if not {w.toks[i] for i in _verbs_of(w)} & _PLACING:
        raise PlanningError(
            f"Say where to put the {colour} {noun} ({w.text!r}): e.g. 'put the {colour} "
            f"{noun} on the {second.colors[0]} {dest_noun}'. {_SUPPORTED}"
        )
    spec = TaskSpec(
        category=C.PLACE_ON,
        color=colour,
        objects=(object_phrase(first.kind or "cube", first.noun or "cube", colour),),
        destination=object_phrase(second.kind or "cube", second.noun or "cube", second.colors[0]),
    )
    return spec, _span(first) | _span(second)


def _stack(w: _Words) -> tuple[TaskSpec, set[int]]:
    blocks = _of_kind(w, set(GRASPABLE))
    if any(m.kind == "shape" for m in blocks):
        raise PlanningError(f"Only blocks can be stacked ({w.text!r}). {_SUPPORTED}")
    block = blocks[0]
    places = _of_kind(w, {"plane", "target", "zone"})
    if _of_kind(w, {"bin"}):
        raise PlanningError(f"Only the rubbish goes into the bin ({w.text!r}). {_SUPPORTED}")
    if len(places) > 1:
        raise PlanningError(f"Give one destination ({w.text!r}). {_SUPPORTED}")
    place_colours = [c for p in places for c in p.colors if c not in {"green", "lime"}]
    colours = list(dict.fromkeys([*block.colors, *place_colours]))
    if len(colours) > 1:
        raise _several_colours(w, colours)
    _one_object(w)
    colour = _colour_of(w, block, "blocks")
    numbers = [m.count for m in w.mentions if m.count is not None]
    loose = [i for i, r in enumerate(w.roles) if r == "number" and not _in_mentions(w, i)]
    if len(numbers) != 1 or loose:
        raise PlanningError(
            f"Say how many {colour} blocks to stack, once ({w.text!r}): {_COUNTS_TEXT}; e.g. "
            f"'stack 3 {colour} blocks'."
        )
    if not _has_verb(w, C.STACK):
        raise _no_verb(w, "blocks")
    value = numbers[0]
    assert value is not None
    if value != int(value) or int(value) not in STACK_COUNTS:
        raise PlanningError(
            f"A stack can have {_COUNTS_TEXT} blocks; the command asks for {value:g}."
        )
    used = _span(block)
    for p in places:
        used |= _span(p)
    spec = TaskSpec(
        category=C.STACK,
        color=colour,
        count=int(value),
        objects=(f"{colour} cube",),
        destination="target plane",
    )
    return spec, used


def _in_mentions(w: _Words, i: int) -> bool:
    return any(m.start <= i < m.end for m in w.mentions)


def _rubbish(w: _Words) -> tuple[TaskSpec, set[int]]:
    rubbish = _of_kind(w, {"rubbish"})
    bins = _of_kind(w, {"bin"})
    colours = [c for m in rubbish for c in m.colors if c != "silver"]
    if colours or any(m.colors for m in bins):
        raise PlanningError(
            f"The rubbish is chosen by what it is, not by colour ({w.text!r}); say 'put the "
            "rubbish in the bin'."
        )
    if bins and bins[0].start < rubbish[0].start:
        raise PlanningError(
            f"Only the rubbish goes into the bin ({w.text!r}); say 'put the rubbish in the "
            f"bin'. {_SUPPORTED}"
        )
    if len(rubbish) > 1 and not (len(rubbish) == 2 and bins == []):
        raise PlanningError(f"There is one piece of rubbish ({w.text!r}). {_SUPPORTED}")
    if any(m.count is not None for m in w.mentions) or "number" in w.roles:
        raise PlanningError(f"There is one piece of rubbish; give no number ({w.text!r}).")
    verbs = [w.toks[i] for i in _verbs_of(w)]
    dispose = any(VERBS.get(v) == frozenset({"pick_and_place"}) or v == "rid" for v in verbs)
    if not verbs:
        raise CommandNotUnderstood(
            f"Could not tell what to do with the rubbish in {w.text!r}. {_SUPPORTED}",
            _reading(w),
        )
    if not bins and not dispose:
        raise PlanningError(
            f"Say where the rubbish goes ({w.text!r}): e.g. 'put the rubbish in the bin'."
        )
    used: set[int] = set()
    for m in (*rubbish, *bins):
        used |= _span(m)
    spec = TaskSpec(category=C.PICK_AND_PLACE, color=None, objects=("rubbish",), destination="bin")
    return spec, used


_BUILDERS = {
    C.REACH: _reach,
    C.PUSH: _push,
    C.PICK_AND_LIFT: _pick_and_lift,
    C.PLACE_ON: _place_on,
    C.STACK: _stack,
    C.PICK_AND_PLACE: _rubbish,
}

# ---------------------------------------------------------------------- accounting
_ALWAYS = {"determiner", "courtesy", "conj", "adjective", "pronoun"}
_ALLOWED_ROLES: dict[Category, set[str]] = {
    C.REACH: _ALWAYS | {"to", "of", "particle", "manner", "near"},
    C.PUSH: _ALWAYS | {"to", "of", "on", "particle", "manner"},
    C.PICK_AND_LIFT: _ALWAYS | {"to", "of", "particle", "on"},
    C.PICK_AND_PLACE: _ALWAYS | {"to", "of", "particle", "on"},
    C.STACK: _ALWAYS | {"to", "of", "on", "particle"},
    C.PLACE_ON: _ALWAYS | {"of", "on", "particle"},
}
_ALLOWED_KINDS: dict[Category, set[str]] = {
    C.REACH: {"self", "table"},
    C.PUSH: {"self", "table"},
    C.PICK_AND_LIFT: {"self", "table"},
    C.PICK_AND_PLACE: {"self", "table"},
    C.STACK: {"self", "structure", "table"},
    C.PLACE_ON: {"self", "table"},
}
_ALLOWED_PARTICLES: dict[Category, set[str]] = {
    C.REACH: {"over", "up", "out"},
    C.PUSH: {"down", "on", "off", "up", "over"},
    C.PICK_AND_LIFT: {"up", "over", "off", "high", "upward", "upwards", "aloft"},
    C.PICK_AND_PLACE: {"up", "away", "out", "over", "down", "off", "go"},
    C.STACK: {"up", "down", "out", "over", "go", "off"},
    C.PLACE_ON: {"up", "down", "over", "go", "off"},
}


def _account(w: _Words, category: Category, used: set[int]) -> None:
    """Refuse (naming it) any part of the command the chosen task does not use."""
    left: list[int] = []
    for i, role in enumerate(w.roles):
        if i in used:
            continue
        t = w.toks[i]
        if role == "verb":
            if category.value in VERBS[t] or (
                category is C.PUSH and VERBS[t] == frozenset({"light"})
            ):
                continue
            if (category is C.PICK_AND_PLACE and t == "rid") or t == "make":
                continue  # "get rid of"; "make the robot reach ...", "make a stack"
        elif role == "noun" or role == "color" or role == "number":
            kind = _kind_at(w, i)
            if role == "noun" and kind in _ALLOWED_KINDS[category]:
                before = [x for x in w.toks[:i] if x not in DETERMINERS]
                loose = category in (C.REACH, C.PUSH, C.PICK_AND_LIFT)
                if kind != "table" or loose or (before and before[-1] in {"from", "off"}):
                    continue
            if role == "number" and category is C.STACK and _in_mentions(w, i):
                continue
        elif role == "particle":
            if t in _ALLOWED_PARTICLES[category]:
                continue
        elif (
            (role == "to" and category is C.PLACE_ON and t in {"up", "over"})
            or role in _ALLOWED_ROLES[category]
            or (role in {"unsupported", "with", "of"} and t in _SELF_TOOLS)
        ):
            continue
        left.append(i)
    if not left:
        return
    unknown = [i for i in left if w.roles[i] == "unknown"]
    if len(unknown) == len(left):
        words = ", ".join(repr(w.toks[i]) for i in unknown)
        raise _not_understood(w, f"the rules do not know {words}")
    first = next(i for i in left if w.roles[i] != "unknown")
    raise PlanningError(
        f"hammr cannot plan '{w.clause(first)}' in {w.text!r}: the rest reads as a "
        f"{category.value} task, which does not use '{w.toks[first]}', and hammr does not make "
        f"a plan that leaves part of a command out. {_SUPPORTED}"
    )
