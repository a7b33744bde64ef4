"""Words -> task spec and edit operations, by rules.

:func:`parse_command` reads a command ("grab the crimson cube and raise it") into a
:class:`TaskSpec`; :func:`parse_edits` reads an edit request ("raise the approach height by
2 cm and skip step 9") into :data:`EditOp` values. Both never guess: a command or edit they
cannot read raises :class:`CommandNotUnderstood` / :class:`EditNotUnderstood` (subclasses of
:class:`~hammr.errors.PlanningError` / :class:`~hammr.errors.EditError`, so a language model
may be asked instead), and one they read but must refuse (ambiguous, unsupported, negated)
raises the plain error. :func:`canonical_spec` validates a spec from any source (rules or a
language model) and puts its phrases in canonical form.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterable, Sequence
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hammr.colors import COLOR_NAMES
from hammr.errors import EditError, PlanningError
from hammr.plan import Category

__all__ = [
    "MAX_COMMAND_LENGTH",
    "STACK_COUNTS",
    "CommandNotUnderstood",
    "EditNotUnderstood",
    "EditOp",
    "ParameterEdit",
    "StepEdit",
    "TaskSpec",
    "canonical_spec",
    "known_parameter_aliases",
    "parse_command",
    "parse_edits",
]

MAX_COMMAND_LENGTH = 300
"""Longest command or edit request accepted, characters."""

STACK_COUNTS = (2, 3, 4)
"""How many blocks a stack may have (the scene holds four of the target colour)."""

_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


class CommandNotUnderstood(PlanningError):
    """The rules could not read the command at all (a language model may be asked)."""


class EditNotUnderstood(EditError):
    """The rules could not read the edit request at all (a language model may be asked)."""


class TaskSpec(BaseModel):
    """What a command asks for, before any template is applied.

    Attributes:
        category: the kind of manipulation.
        color: RLBench colour name of the primary object (``hammr.colors``), or ``None``.
        count: blocks to stack (2-4) for ``stack``, else 1.
        objects: perception phrases of the objects to act on, e.g. ``("red cube",)``.
        destination: ``"lift target"``, ``"bin"``, ``"target plane"`` or ``None``.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    category: Category
    color: str | None = None
    count: int = Field(default=1, ge=1)
    objects: tuple[str, ...] = Field(min_length=1)
    destination: str | None = None

    @field_validator("color")
    @classmethod
    def _known_color(cls, value: str | None) -> str | None:
        if value is not None and value not in COLOR_NAMES:
            raise ValueError(f"colour {value!r} is not one of: {', '.join(COLOR_NAMES)}")
        return value


class ParameterEdit(BaseModel):
    """Change one parameter: set it to ``value`` or move it up or down by ``value``.

    ``value`` is in ``unit`` (m, cm or mm), finite and not negative.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["parameter"] = "parameter"
    parameter: str = Field(min_length=1)
    op: Literal["set", "increase", "decrease"]
    value: float = Field(ge=0, allow_inf_nan=False)
    unit: Literal["m", "cm", "mm"] = "m"

    @property
    def metres(self) -> float:
        """``value`` converted to metres."""
        return self.value * _UNITS[self.unit]


class StepEdit(BaseModel):
    """A structural edit: remove a step, or reset parameters (all, or those of one step).

    ``step`` is the 1-based index in the plan being edited (``None`` with
    ``reset_parameters`` means every parameter).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["step"] = "step"
    op: Literal["remove", "reset_parameters"]
    step: int | None = Field(default=None, ge=1)


EditOp = Annotated[ParameterEdit | StepEdit, Field(discriminator="kind")]
"""One edit operation (discriminated by ``kind``)."""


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

_COLOR_SYNONYMS = {
    "grey": "gray",
    "crimson": "red",
    "scarlet": "red",
    "burgundy": "maroon",
    "aqua": "cyan",
    "fuchsia": "magenta",
    "pink": "rose",
}
_COLOR_COMPOUNDS = {
    ("dark", "red"): "maroon",
    ("dark", "blue"): "navy",
    ("navy", "blue"): "navy",
    ("dark", "green"): "green",
    ("light", "green"): "lime",
    ("bright", "green"): "lime",
    ("lime", "green"): "lime",
    ("olive", "green"): "olive",
    ("sky", "blue"): "azure",
    ("light", "gray"): "silver",
    ("light", "grey"): "silver",
}
_COLOR_MODIFIERS = {"dark", "light", "bright", "pale", "deep", "pastel", "neon", "sky"}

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
def _check_text(text: object, what: str, error: type[Exception], hint: str = "") -> str:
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


def _tokens(text: str) -> list[str]:
    text = text.lower().replace("\u2019", "'").replace("-", " ").replace("_", " ")
    return re.findall(r"[a-z]+(?:'[a-z]+)?|\d+(?:\.\d+)?", text)


def _find_colors(tokens: Sequence[str]) -> list[str]:
    """Canonical colour names in order of appearance; refuses modifiers it cannot resolve."""
    found: list[str] = []
    i = 0
    while i < len(tokens):
        if i + 1 < len(tokens) and (tokens[i], tokens[i + 1]) in _COLOR_COMPOUNDS:
            found.append(_COLOR_COMPOUNDS[(tokens[i], tokens[i + 1])])
            i += 2
            continue
        word = tokens[i]
        name = _COLOR_SYNONYMS.get(word, word)
        if name in COLOR_NAMES:
            found.append(name)
        elif word in _COLOR_MODIFIERS and i + 1 < len(tokens):
            nxt = _COLOR_SYNONYMS.get(tokens[i + 1], tokens[i + 1])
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


def parse_command(text: object) -> TaskSpec:
    """Read a command into a :class:`TaskSpec` by rules.

    Raises:
        CommandNotUnderstood: no supported task could be recognised at all.
        PlanningError: the command is empty, too long or not text; or it is ambiguous
            (several tasks or colours), negated, lacks its colour or count, or asks for
            something unsupported. The message says what was not understood and what is
            supported.
    """
    command = _check_text(text, "command", PlanningError)
    tokens = _tokens(command)
    words = set(tokens)
    joined = " ".join(tokens)

    negated = words & _NEGATIONS or " do not " in f" {joined} "
    if negated:
        raise PlanningError(
            f"Negated commands are not supported ({command!r}): say only what the robot should "
            f"do. {_SUPPORTED}"
        )

    repeated = words & {"twice", "thrice", "again", "repeatedly", "times"}
    if repeated:
        raise PlanningError(
            f"Repeating an action ({', '.join(sorted(repeated))}) is not supported: give one "
            f"task, once. {_SUPPORTED}"
        )

    has_cube = bool(words & _CUBE)
    has_sphere = bool(words & _SPHERE)
    has_target = bool(words & _TARGET)
    has_button = bool(words & _BUTTON)
    has_rubbish = bool(words & _RUBBISH)
    has_bin = _mentions_bin(tokens)
    stack_cue = bool(words & _STACK_VERBS) or "on top of each other" in joined

    if stack_cue and (has_sphere or has_button) and not has_cube:
        raise PlanningError(f"Only blocks can be stacked ({command!r}). {_SUPPORTED}")
    claimed: list[Category] = []
    if has_rubbish:
        claimed.append(Category.PICK_AND_PLACE)
    if has_button:
        claimed.append(Category.PUSH)
    if stack_cue:
        claimed.append(Category.STACK)
    if has_cube and not stack_cue and not has_rubbish:
        claimed.append(Category.PICK_AND_LIFT)
    if has_sphere or (has_target and not (has_cube or has_rubbish or stack_cue)):
        claimed.append(Category.REACH)

    if not claimed:
        if has_bin:
            raise PlanningError(
                "Only the rubbish goes into the bin; say 'put the rubbish in the bin'. "
                + _SUPPORTED
            )
        raise CommandNotUnderstood(
            f"Could not tell which task {command!r} asks for: it names no object hammr knows "
            f"(block, cube, sphere, ball, target, button, rubbish, bin). {_SUPPORTED}"
        )
    if len(claimed) > 1:
        names = " and ".join(c.value for c in claimed)
        raise PlanningError(
            f"The command {command!r} is ambiguous: it reads as several tasks ({names}). Give one "
            f"task per command. {_SUPPORTED}"
        )
    category = claimed[0]

    colour_tokens = _strip_plane_colour(tokens) if category is Category.STACK else tokens
    colors = _find_colors(colour_tokens)
    distinct = list(dict.fromkeys(colors))
    numbers = _numbers(tokens)

    if category is Category.PICK_AND_PLACE:
        return _rubbish_spec(command, words, distinct, numbers, has_bin)

    verbs = {
        Category.PUSH: _PUSH_VERBS,
        Category.PICK_AND_LIFT: _PICK_VERBS,
        Category.REACH: _REACH_VERBS,
        Category.STACK: _STACK_VERBS | {"on"},
    }[category]
    if category is Category.REACH and words & _PICK_VERBS - {"get"}:
        raise PlanningError(
            f"Target spheres are only reached, not grasped ({command!r}); say 'reach the red "
            f"target'. {_SUPPORTED}"
        )
    if category is Category.PUSH and words & _PICK_VERBS - {"get"}:
        raise PlanningError(f"A button is pressed, not picked up ({command!r}). {_SUPPORTED}")
    if category is Category.STACK and (has_sphere or has_button):
        raise PlanningError(f"Only blocks can be stacked ({command!r}). {_SUPPORTED}")
    if category is Category.PICK_AND_LIFT and has_bin:
        raise PlanningError(
            f"Only the rubbish goes into the bin, not a block ({command!r}). {_SUPPORTED}"
        )
    if not words & verbs:
        if category is Category.PICK_AND_LIFT and words & (_PUSH_VERBS | _REACH_VERBS):
            raise PlanningError(
                f"Blocks can be picked up and lifted or stacked, nothing else ({command!r}). "
                f"{_SUPPORTED}"
            )
        raise CommandNotUnderstood(
            f"Could not tell what to do with the {_NOUN[category]} in {command!r}: no action "
            f"word hammr knows. {_SUPPORTED}"
        )

    if len(distinct) > 1:
        raise PlanningError(
            f"The command {command!r} names several colours ({', '.join(distinct)}); name only "
            f"the colour of the object to act on. {_SUPPORTED}"
        )
    if not distinct and category is not Category.PUSH:
        raise PlanningError(
            f"The command {command!r} does not say which {_NOUN[category]}: the scene holds "
            "several, so "
            f"name its colour, one of: {', '.join(COLOR_NAMES)}."
        )
    color = distinct[0] if distinct else None

    count = 1
    if category is Category.STACK:
        if len(numbers) != 1:
            raise PlanningError(
                f"Say how many {color} blocks to stack, once ({command!r}): "
                f"{_COUNTS_TEXT}; e.g. 'stack 3 {color} blocks'."
            )
        value = numbers[0]
        if value != int(value) or int(value) not in STACK_COUNTS:
            raise PlanningError(
                f"A stack can have {_COUNTS_TEXT} blocks; the command asks for {value:g}."
            )
        count = int(value)
    elif numbers:
        raise PlanningError(
            f"Numbers are only read as the block count of a stack ({command!r}); to change "
            "heights or depths, edit the plan after it is made. " + _SUPPORTED
        )
    elif category is not Category.REACH and re.search(r"\b(?:all|both|every)\b", joined):
        raise PlanningError(f"Act on one object per command ({command!r}). {_SUPPORTED}")

    return _spec(category, color, count)


def _rubbish_spec(
    command: str,
    words: set[str],
    colors: list[str],
    numbers: list[float],
    has_bin: bool,
) -> TaskSpec:
    if words & (_CUBE | _SPHERE):
        raise PlanningError(
            f"Only the rubbish goes into the bin ({command!r}); blocks and spheres do not. "
            f"{_SUPPORTED}"
        )
    if [c for c in colors if c != "silver"]:
        raise PlanningError(
            f"The rubbish is chosen by what it is, not by colour ({command!r}); say 'put the "
            "rubbish in the bin'."
        )
    if numbers:
        raise PlanningError(f"There is one piece of rubbish; give no number ({command!r}).")
    verbs = words & (_PICK_VERBS | _PLACE_VERBS | _DISPOSE_VERBS)
    if not verbs:
        raise CommandNotUnderstood(
            f"Could not tell what to do with the rubbish in {command!r}. {_SUPPORTED}"
        )
    if not has_bin and not words & _DISPOSE_VERBS:
        raise PlanningError(
            f"Say where the rubbish goes ({command!r}): e.g. 'put the rubbish in the bin'."
        )
    return _spec(Category.PICK_AND_PLACE, None, 1)


def _spec(category: Category, color: str | None, count: int) -> TaskSpec:
    noun = {
        Category.REACH: "sphere",
        Category.PUSH: "button",
        Category.PICK_AND_LIFT: "cube",
        Category.PICK_AND_PLACE: "rubbish",
        Category.STACK: "cube",
    }[category]
    phrase = noun if color is None else f"{color} {noun}"
    return TaskSpec(
        category=category,
        color=color,
        count=count,
        objects=(phrase,),
        destination=_DESTINATIONS[category],
    )


_NOUN = {
    Category.REACH: "target",
    Category.PUSH: "button",
    Category.PICK_AND_LIFT: "block",
    Category.PICK_AND_PLACE: "rubbish",
    Category.STACK: "blocks",
}
_COUNTS_TEXT = "2, 3 or 4"

_DESTINATIONS: dict[Category, str | None] = {
    Category.REACH: None,
    Category.PUSH: None,
    Category.PICK_AND_LIFT: "lift target",
    Category.PICK_AND_PLACE: "bin",
    Category.STACK: "target plane",
}
_DESTINATION_WORDS: dict[Category, set[str]] = {
    Category.PICK_AND_LIFT: {"lift", "target", "zone", "goal", "area", "marker"},
    Category.PICK_AND_PLACE: _BIN | {"trash", "garbage", "waste", "rubbish"},
    Category.STACK: _PLANE | {"target", "area", "zone", "goal", "light", "green"},
}
_OBJECT_NOUNS: dict[Category, set[str]] = {
    Category.REACH: _SPHERE | _TARGET,
    Category.PUSH: _BUTTON,
    Category.PICK_AND_LIFT: _CUBE,
    Category.PICK_AND_PLACE: _RUBBISH | {"silver", "crumpled", "piece", "of"},
    Category.STACK: _CUBE,
}


def canonical_spec(spec: object) -> TaskSpec:
    """Validate a spec from any source and return it in canonical form.

    The category decides the object noun and the destination; ``objects`` and
    ``destination`` must agree with them (synonyms allowed: "red block" for "red cube",
    "basket" for "bin"), ``color`` is required except for the rubbish (which has none), and
    ``count`` is 2-4 for a stack and 1 otherwise.

    Raises:
        PlanningError: the spec is malformed or does not describe a supported task.
    """
    if isinstance(spec, dict):
        try:
            spec = TaskSpec.model_validate(spec)
        except ValidationError as exc:
            raise PlanningError(f"The task spec is malformed: {exc.errors()[0]['msg']}.") from None
    if not isinstance(spec, TaskSpec):
        raise PlanningError(f"A task spec must be a TaskSpec, not {type(spec).__name__}.")
    category = spec.category
    if category is Category.PICK_AND_PLACE:
        if spec.color is not None:
            raise PlanningError("The rubbish has no colour to choose by; color must be None.")
    elif spec.color is None and category is not Category.PUSH:
        raise PlanningError(f"A {category.value} task needs the colour of its object.")
    if category is Category.STACK:
        if spec.count not in STACK_COUNTS:
            raise PlanningError(f"A stack can have {_COUNTS_TEXT} blocks, not {spec.count}.")
    elif spec.count != 1:
        raise PlanningError(f"A {category.value} task acts on one object, not {spec.count}.")
    if len(spec.objects) != 1:
        raise PlanningError(
            f"A {category.value} task acts on one kind of object, not {spec.objects}."
        )
    words = _tokens(spec.objects[0])
    colors = list(dict.fromkeys(_find_colors(words)))
    expected = [] if spec.color is None else [spec.color]
    if category is Category.PICK_AND_PLACE:
        colors = [c for c in colors if c != "silver"]
    nouns = [w for w in words if w not in {"the", "a", "an"} and w not in COLOR_NAMES]
    nouns = [w for w in nouns if _COLOR_SYNONYMS.get(w) is None and w not in _COLOR_MODIFIERS]
    if colors != expected or not nouns or not set(nouns) <= _OBJECT_NOUNS[category]:
        raise PlanningError(
            f"The object {spec.objects[0]!r} does not fit a {category.value} task"
            + (f" with colour {spec.color}" if spec.color else "")
            + "."
        )
    wanted = _DESTINATIONS[category]
    if wanted is None:
        if spec.destination is not None:
            raise PlanningError(f"A {category.value} task has no destination.")
    else:
        dest_words = [w for w in _tokens(spec.destination or "") if w not in {"the", "a", "an"}]
        if not dest_words or not set(dest_words) <= _DESTINATION_WORDS[category]:
            raise PlanningError(
                f"A {category.value} task's destination is the {wanted}, not {spec.destination!r}."
            )
    return _spec(category, spec.color, spec.count)


# ============================================================================ edits
_PARAMETER_ALIASES: dict[str, tuple[str, ...]] = {
    "approach_height": (
        "approach height",
        "approach distance",
        "hover height",
        "approach",
        "hover",
    ),
    "grasp_offset": (
        "grasp offset",
        "grasp depth",
        "grip offset",
        "grip depth",
        "grasp",
        "grip",
    ),
    "lift_height": ("lift height", "lift distance", "lifting height", "lift"),
    "push_depth": ("push depth", "press depth", "pressing depth", "push", "press"),
    "drop_height": (
        "bin drop height",
        "drop height",
        "release height",
        "place height",
        "placing height",
        "drop distance",
        "drop",
    ),
    "stack_spacing": (
        "stack spacing",
        "block spacing",
        "layer spacing",
        "layer height",
        "spacing",
    ),
}
_INCREASE = {
    "increase",
    "raise",
    "add",
    "higher",
    "more",
    "bigger",
    "larger",
    "longer",
    "deeper",
    "up",
    "extend",
    "lengthen",
}
_DECREASE = {
    "decrease",
    "reduce",
    "lower",
    "less",
    "smaller",
    "shorter",
    "shallower",
    "down",
    "subtract",
    "shrink",
    "cut",
}
_SET = {"set", "make", "change", "use", "put", "adjust"}
_LIST_WORDS = {"both", "to", "by", "of", "it", "its", "=", "each", "all"}
"""Words allowed beside parameter names that share a value given later ("set both ... to")."""
_REMOVE = {"remove", "delete", "skip", "drop", "omit", "cut", "leave"}
_FILLER = {"please", "ok", "okay", "also", "then", "and", "the", "a", "thanks", "plus"}

_UNIT_WORDS: dict[str, Literal["m", "cm", "mm"]] = {
    "m": "m",
    "meter": "m",
    "meters": "m",
    "metre": "m",
    "metres": "m",
    "cm": "cm",
    "centimeter": "cm",
    "centimeters": "cm",
    "centimetre": "cm",
    "centimetres": "cm",
    "mm": "mm",
    "millimeter": "mm",
    "millimeters": "mm",
    "millimetre": "mm",
    "millimetres": "mm",
}
_QUANTITY = re.compile(
    r"(?<![\w.])(-?\d+(?:\.\d+)?|-?\.\d+)\s*("
    + "|".join(sorted(_UNIT_WORDS, key=len, reverse=True))
    + r")?(?![\w])"
)
_EDIT_EXAMPLES = (
    "Examples: 'set approach height to 12 cm', 'increase grasp offset to 0.02 m', 'lower the "
    "lift height by 2 cm', 'remove step 9', 'reset parameters'."
)


def _edit_words(text: str) -> str:
    text = text.lower().replace("\u2019", "'").replace("_", " ")
    text = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", text)
    text = re.sub(r"[^a-z0-9.+=,;\-\s]", " ", text)
    for word, number in {**_NUMBER_WORDS, **_ORDINALS}.items():
        text = re.sub(rf"\b{word}\b", str(number), text)
    return " ".join(text.split())


def _clauses(text: str) -> list[str]:
    parts = re.split(r",|;|\band\b|\bthen\b|\balso\b|\bplus\b", text)
    return [p.strip(" .") for p in parts if p.strip(" .")]


@functools.lru_cache(maxsize=64)
def _alias_pattern(names: tuple[str, ...]) -> tuple[re.Pattern[str], dict[str, str]]:
    """One regex matching any parameter phrase (longest first), and phrase -> name."""
    phrases = {alias: name for name, group in _PARAMETER_ALIASES.items() for alias in group}
    for name in names:
        phrases.setdefault(name.replace("_", " "), name)
    ordered = sorted(phrases, key=len, reverse=True)
    pattern = re.compile(r"\b(" + "|".join(re.escape(p) for p in ordered) + r")\b")
    return pattern, phrases


def _find_parameters(clause: str, names: Sequence[str]) -> tuple[list[str], str]:
    """Canonical parameter names in the clause (in order), and the clause without them."""
    pattern, phrases = _alias_pattern(tuple(names))
    found = [phrases[m.group(1)] for m in pattern.finditer(clause)]
    rest = pattern.sub(" _ ", clause)
    return list(dict.fromkeys(found)), " ".join(rest.split())


def _step_number(clause: str) -> int | None:
    match = re.search(r"\bsteps?\s+(?:number\s+|no\s+|#\s*)?(\d+)\b", clause)
    if match is None:
        match = re.search(r"\b(\d+)(?:st|nd|rd|th)?\s+step\b", clause)
    return None if match is None else int(match.group(1))


def parse_edits(text: object, parameter_names: Iterable[str]) -> list[ParameterEdit | StepEdit]:
    """Read an edit request into edit operations, in the order given.

    ``parameter_names`` are the parameters of the plan being edited; parameters may be named
    in natural words ("approach height", "grasp", "drop"). Values need a unit (m, cm, mm).
    Step numbers refer to the plan as it was shown, before this edit.

    A parameter named without a value the rules can read ("make it gentler on the
    approach", "raise the approach height a bit") is not understood, so a language model
    may be asked; the message says what to write instead. Parameters named without a value
    share the value of a following clause only when that clause has no verb of its own
    ("increase the approach and lift height by 2 cm").

    Raises:
        EditNotUnderstood: some part of the request could not be read.
        EditError: the request is empty, too long or not text, names a parameter the plan
            does not have, omits a unit, or is self-contradictory.
    """
    request = _check_text(text, "edit request", EditError, _EDIT_EXAMPLES)
    names = list(parameter_names)
    ops: list[ParameterEdit | StepEdit] = []
    pending: list[str] = []
    pending_direction: Literal["increase", "decrease"] | None = None
    last_structural: str | None = None
    for clause in _clauses(_edit_words(request)):
        op, pending, pending_direction, last_structural = _parse_clause(
            clause, names, pending, pending_direction, last_structural, request
        )
        ops.extend(op)
    if pending:
        raise _no_value(request, pending)
    if not ops:
        raise EditNotUnderstood(f"Could not read an edit in {request!r}. {_EDIT_EXAMPLES}")
    return ops


def _parse_clause(
    clause: str,
    names: list[str],
    pending: list[str],
    pending_direction: Literal["increase", "decrease"] | None,
    last_structural: str | None,
    request: str,
) -> tuple[
    list[ParameterEdit | StepEdit], list[str], Literal["increase", "decrease"] | None, str | None
]:
    words = clause.split()
    word_set = set(words)

    # ---- structural edits
    if word_set & {"reset", "restore", "default", "defaults", "original"} and not (
        word_set & (_INCREASE | _DECREASE) - {"up", "down"}
    ):
        step = _step_number(clause)
        params, _ = _find_parameters(clause, names)
        if params:
            raise EditError(
                f"Resetting one parameter is not supported ({clause!r}); say 'reset parameters' "
                f"to restore every default, or set {params[0].replace('_', ' ')} to a value."
            )
        ops: list[ParameterEdit | StepEdit] = [StepEdit(op="reset_parameters", step=step)]
        return ops, pending, pending_direction, "reset_parameters"
    step = _step_number(clause)
    if step is not None or (last_structural and re.fullmatch(r"\d+", clause)):
        if step is None:
            step = int(clause)
        if word_set & _REMOVE or (last_structural == "remove" and not word_set & _SET):
            return [StepEdit(op="remove", step=step)], pending, pending_direction, "remove"
        raise EditNotUnderstood(
            f"Could not read what to do with step {step} in {request!r}: steps can be removed "
            f"('remove step {step}') or have their parameters reset ('reset step {step}')."
        )

    # ---- parameter edits
    params, rest = _find_parameters(clause, names)
    unknown = [p for p in params if p not in names]
    if unknown:
        raise EditError(
            f"This plan has no {unknown[0]}; its parameters are: {', '.join(names)}. "
            f"The plan is unchanged."
        )
    quantities = list(_QUANTITY.finditer(rest))
    rest_words = set(rest.replace("=", " = ").split())
    direction = _direction(rest_words, clause)

    if not quantities:
        if params:
            loose = rest_words - _FILLER - _SET - _INCREASE - _DECREASE - _LIST_WORDS - {"_"}
            if loose:
                # e.g. "make it gentler on the approach": a parameter, but no value and no
                # amount the rules can read; a language model may read it.
                raise _no_value(request, params)
            return [], [*pending, *params], _combine(direction, pending_direction, clause), None
        content = rest_words - _FILLER - {"_"}
        if content and content <= _INCREASE | _DECREASE:
            return [], pending, _combine(direction, pending_direction, clause), last_structural
        if content:
            if re.search(r"\b(?:height|offset|depth|distance)\b", clause):
                raise EditError(
                    f"Which parameter does {clause!r} mean? This plan has: {', '.join(names)}."
                )
            raise EditNotUnderstood(f"Could not read {clause!r} in {request!r}. {_EDIT_EXAMPLES}")
        return [], pending, pending_direction, last_structural
    if len(quantities) > 1:
        raise EditError(f"Give one value per parameter ({clause!r}). {_EDIT_EXAMPLES}")
    before = rest[: quantities[0].start()].split()
    if set(before) - _FILLER - _SET - _INCREASE - _DECREASE - _LIST_WORDS - {"_"}:
        # "make it gentler on the approach and set ... to 5 cm": words the rules cannot read
        # stand between the parameter and its value.
        raise EditNotUnderstood(f"Could not read {clause!r} in {request!r}. {_EDIT_EXAMPLES}")
    if pending and set(before) & (_SET | _INCREASE | _DECREASE):
        # "raise the approach height and set the lift height to 5 cm": the value has its own
        # verb, so it does not also belong to the parameters named before it.
        raise _no_value(request, pending)
    targets = [*pending, *params]
    if not targets:
        raise EditNotUnderstood(
            f"Which parameter should {quantities[0].group(0)!r} apply to in {request!r}? This "
            f"plan has: {', '.join(names)}."
        )
    number, unit_word = quantities[0].group(1), quantities[0].group(2)
    if unit_word is None:
        raise EditError(
            f"Give a unit with {number} in {clause!r}: m, cm or mm (e.g. '{number} cm'). "
            "The plan is unchanged."
        )
    value = float(number)
    if value < 0 or not math.isfinite(value):
        raise EditError(
            f"Values are given as positive sizes ({number} in {clause!r}); to lower a "
            "parameter say 'decrease ... by' or 'set ... to'."
        )
    direction = _combine(direction, pending_direction, clause)
    after = set(rest[quantities[0].end() :].split())
    if "by" in before:
        if direction is None:
            raise EditError(
                f"Say whether to increase or decrease by {number} {unit_word} ({clause!r})."
            )
        op: Literal["set", "increase", "decrease"] = direction
    elif "to" in before or "=" in before or "of" in before:
        op = "set"
    elif direction is not None and re.search(
        r"\b(?:higher|lower|more|less|bigger|smaller|larger|longer|shorter|deeper|shallower|up|"
        r"down)\b",
        rest[quantities[0].end() :],
    ):
        op = direction
    elif direction is not None:
        raise EditError(
            f"Say 'to' for a new value or 'by' for a change in {clause!r} "
            f"(e.g. '{direction} {targets[0].replace('_', ' ')} by {number} {unit_word}')."
        )
    elif after - _FILLER - _LIST_WORDS - {"_"}:
        # "make the approach 2 cm gentler": a value whose meaning the rules cannot read.
        raise EditNotUnderstood(
            f"Could not read what {number} {unit_word} should do in {clause!r}; say 'set "
            f"{targets[0].replace('_', ' ')} to {number} {unit_word}' or 'increase / decrease "
            f"{targets[0].replace('_', ' ')} by {number} {unit_word}'."
        )
    else:
        op = "set"
    unit = _UNIT_WORDS[unit_word]
    edits = [ParameterEdit(parameter=p, op=op, value=value, unit=unit) for p in targets]
    return list(edits), [], None, None


def _no_value(request: str, params: Sequence[str]) -> EditNotUnderstood:
    """The error for a request that names parameters but gives them no readable value."""
    first = params[0].replace("_", " ")
    return EditNotUnderstood(
        f"The request {request!r} names {', '.join(params)} but gives no value the rules can "
        f"read; say e.g. 'set {first} to 12 cm' or 'increase {first} by 2 cm'."
    )


def _combine(
    direction: Literal["increase", "decrease"] | None,
    pending: Literal["increase", "decrease"] | None,
    clause: str,
) -> Literal["increase", "decrease"] | None:
    if direction and pending and direction != pending:
        raise EditError(f"The request asks to both increase and decrease ({clause!r}); say one.")
    return direction or pending


def _direction(words: set[str], clause: str) -> Literal["increase", "decrease"] | None:
    up = bool(words & _INCREASE)
    down = bool(words & _DECREASE)
    if up and down:
        raise EditError(f"{clause!r} asks to both increase and decrease; say one.")
    if up:
        return "increase"
    if down:
        return "decrease"
    return None


def known_parameter_aliases() -> dict[str, tuple[str, ...]]:
    """Parameter name -> the natural phrases :func:`parse_edits` reads for it."""
    return dict(_PARAMETER_ALIASES)
