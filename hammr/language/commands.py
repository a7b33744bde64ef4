"""Commands in words -> a :class:`TaskSpec`, by rules; :func:`canonical_spec` for any source.

:func:`parse_command` never guesses: a command it cannot read raises
:class:`CommandNotUnderstood` (a subclass of :class:`~hammr.errors.PlanningError`, so a
language model may be asked), and one it reads but must refuse (ambiguous, unsupported,
negated) raises the plain error. :func:`canonical_spec` validates a spec from any source (rules
or a language model) and puts its phrases in canonical form.
"""

from __future__ import annotations

import re

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hammr.colors import COLOR_MODIFIERS, COLOR_NAMES, COLOR_SYNONYMS
from hammr.errors import PlanningError
from hammr.language.vocabulary import (
    _BIN,
    _BUTTON,
    _CUBE,
    _DISPOSE_VERBS,
    _NEGATIONS,
    _PICK_VERBS,
    _PLACE_VERBS,
    _PLANE,
    _PUSH_VERBS,
    _REACH_VERBS,
    _RUBBISH,
    _SPHERE,
    _STACK_VERBS,
    _SUPPORTED,
    _TARGET,
    STACK_COUNTS,
    _find_colors,
    _mentions_bin,
    _numbers,
    check_text,
)
from hammr.language.vocabulary import tokens as split_words
from hammr.plan import Category

__all__ = ["CommandNotUnderstood", "TaskSpec", "canonical_spec", "parse_command"]


class CommandNotUnderstood(PlanningError):
    """The rules could not read the command at all (a language model may be asked)."""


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


def parse_command(text: object) -> TaskSpec:
    """Read a command into a :class:`TaskSpec` by rules.

    Raises:
        CommandNotUnderstood: no supported task could be recognised at all.
        PlanningError: the command is empty, too long or not text; or it is ambiguous
            (several tasks or colours), negated, lacks its colour or count, or asks for
            something unsupported. The message says what was not understood and what is
            supported.
    """
    command = check_text(text, "command", PlanningError)
    tokens = split_words(command)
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
    words = split_words(spec.objects[0])
    colors = list(dict.fromkeys(_find_colors(words)))
    expected = [] if spec.color is None else [spec.color]
    if category is Category.PICK_AND_PLACE:
        colors = [c for c in colors if c != "silver"]
    nouns = [w for w in words if w not in {"the", "a", "an"} and w not in COLOR_NAMES]
    nouns = [w for w in nouns if COLOR_SYNONYMS.get(w) is None and w not in COLOR_MODIFIERS]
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
        dest_words = [w for w in split_words(spec.destination or "") if w not in {"the", "a", "an"}]
        if not dest_words or not set(dest_words) <= _DESTINATION_WORDS[category]:
            raise PlanningError(
                f"A {category.value} task's destination is the {wanted}, not {spec.destination!r}."
            )
    return _spec(category, spec.color, spec.count)
