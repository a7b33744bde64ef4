"""The task spec a command comes to, and its one validation for every source.

:class:`TaskSpec` is what a command asks for before any template is applied.
:func:`canonical_spec` validates a spec from any source (the rules or a language model) and puts
its phrases in canonical form; :class:`Reading` is what the rules understood of a command they
could not read whole, and :meth:`Reading.admits` says which specs a model may choose for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hammr.colors import COLOR_COMPOUNDS, COLOR_NAMES, canonical_color
from hammr.errors import PlanningError
from hammr.language.vocabulary import (
    DETERMINERS,
    GRASPABLE,
    NEUTRAL_ADJECTIVES,
    NOUN_COMPOUNDS,
    NOUNS,
    tokens,
)
from hammr.plan import Category
from hammr.tasks import registry

if TYPE_CHECKING:
    from hammr.tasks.base import PlanningTask

__all__ = [
    "CommandNotUnderstood",
    "Reading",
    "TaskSpec",
    "canonical_spec",
    "fixed_destination",
    "object_phrase",
    "perceived_destination",
]


class TaskSpec(BaseModel):
    """What a command asks for, before any template is applied.

    Attributes:
        category: the kind of manipulation.
        color: RLBench colour name of the primary object (``hammr.colors``), or ``None``.
        count: blocks to stack (2-4) for ``stack``, else 1.
        objects: perception phrases of the objects to act on, e.g. ``("red cube",)``.
        destination: ``"lift target"``, ``"bin"``, ``"target plane"``, the perceived object
            to put the object on (``"green cube"``, for ``place_on``) or ``None``.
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


@dataclass(frozen=True)
class Reading:
    """What the rules understood of a command they could not read whole.

    Attributes:
        colors: canonical colours the command names, in order.
        kinds: object kinds it names (``"cube"``, ``"sphere"``, ``"button"``, ...).
        count: a number it gives for a group of objects, or ``None``.
        unknown: the words the rules do not know.
    """

    colors: tuple[str, ...] = ()
    kinds: frozenset[str] = frozenset()
    count: int | None = None
    unknown: tuple[str, ...] = ()

    def admits(self, spec: TaskSpec) -> bool:
        """Whether ``spec`` agrees with every part the rules understood.

        Its colours are exactly the named ones (when colours were named), every named object
        kind is one of its objects or its destination, and its count is the named one (when
        one was named). A model
        may only choose among plans the rules can build that keep all of this.
        """
        colours = set(_spec_colours(spec))
        if self.colors and colours != set(self.colors):
            return False
        if self.count is not None and spec.count != self.count:
            return False
        kinds = set(_spec_kinds(spec))
        return self.kinds <= kinds


class CommandNotUnderstood(PlanningError):
    """The rules could not read the command whole (a language model may be asked).

    ``reading`` is what they did understand; a model's answer must agree with it.
    """

    def __init__(self, message: str, reading: Reading | None = None) -> None:
        super().__init__(message)
        self.reading = reading if reading is not None else Reading()


# ====================================================================== phrases
_CANONICAL_NOUN = {"cube": "cube", "sphere": "sphere", "button": "button", "rubbish": "rubbish"}


def _singular(noun: str) -> str:
    if noun.endswith("es") and noun[:-2] in NOUNS:
        return noun[:-2]
    if noun.endswith("s") and noun[:-1] in NOUNS:
        return noun[:-1]
    return noun


def object_phrase(kind: str, noun: str, color: str | None) -> str:
    """The perception phrase of an object: ``"red cube"``, ``"red star"``, ``"button"``."""
    word = _CANONICAL_NOUN.get(kind, _singular(noun))
    return word if color is None else f"{color} {word}"


@dataclass(frozen=True)
class _Phrase:
    colors: tuple[str, ...]
    kind: str | None
    noun: str | None
    other: tuple[str, ...]


def _read_phrase(phrase: str) -> _Phrase:
    """Colours, the noun's kind and word, and any words left over, of a short phrase."""
    words = [w for w in tokens(phrase) if w not in DETERMINERS]
    colors: list[str] = []
    kind: str | None = None
    noun: str | None = None
    other: list[str] = []
    i = 0
    while i < len(words):
        pair = (words[i], words[i + 1]) if i + 1 < len(words) else None
        if pair in COLOR_COMPOUNDS:
            colors.append(COLOR_COMPOUNDS[pair])
            i += 2
            continue
        if pair in NOUN_COMPOUNDS and kind is None:
            kind, noun = NOUN_COMPOUNDS[pair], " ".join(pair)
            i += 2
            continue
        colour = canonical_color(words[i])
        if colour is not None:
            colors.append(colour)
        elif words[i] in NOUNS and kind is None:
            kind, noun = NOUNS[words[i]], words[i]
        elif words[i] not in NEUTRAL_ADJECTIVES:
            other.append(words[i])
        i += 1
    return _Phrase(tuple(colors), kind, noun, tuple(other))


def _task_of(spec: TaskSpec) -> PlanningTask:
    """The registered task of a spec's kind."""
    return registry.of_kind(spec.category)


def _spec_colours(spec: TaskSpec) -> list[str]:
    phrases = [*spec.objects, *([spec.destination] if spec.destination else [])]
    found = [c for p in phrases for c in _read_phrase(p).colors]
    ignored = _task_of(spec).ignored_colours
    return [c for c in found if c not in ignored]


def _spec_kinds(spec: TaskSpec) -> list[str]:
    task = _task_of(spec)
    kinds = [_read_phrase(p).kind for p in spec.objects]
    kinds.append(task.destination_kind or _dest_kind(spec.destination))
    kinds += task.mentioned_kinds(spec)
    return [k for k in kinds if k]


def _dest_kind(destination: str | None) -> str | None:
    return None if destination is None else _read_phrase(destination).kind


def canonical_spec(spec: object) -> TaskSpec:
    """Validate a spec from any source and return it in canonical form.

    The category's task decides the object kind and the destination; ``objects`` and
    ``destination`` must agree with them (synonyms allowed: "red block" for "red cube",
    "basket" for "bin"); ``color`` is required except where the task says otherwise (the
    rubbish has none; a button may have none: the scene may have one); ``count`` is one of the
    task's counts (2-4 for a stack, else 1). A ``place_on`` spec puts one object (``color``)
    on another of a different colour, both named by colour.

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
    task = _task_of(spec)
    if task.colour == "none":
        if spec.color is not None:
            raise PlanningError(task.colourless_error())
    elif spec.color is None and task.colour == "required":
        raise PlanningError(f"A {category.value} task needs the colour of its object.")
    if spec.count not in task.counts:
        raise PlanningError(task.count_error(spec.count))
    if len(spec.objects) != 1:
        raise PlanningError(
            f"A {category.value} task acts on one kind of object, not {spec.objects}."
        )
    obj = _read_phrase(spec.objects[0])
    colors = [c for c in dict.fromkeys(obj.colors) if c not in task.ignored_colours]
    expected = [] if spec.color is None else [spec.color]
    if colors != expected or obj.kind not in task.object_kinds or obj.other or obj.noun is None:
        raise PlanningError(
            f"The object {spec.objects[0]!r} does not fit a {category.value} task"
            + (f" with colour {spec.color}" if spec.color else "")
            + "."
        )
    phrase = object_phrase(obj.kind, obj.noun, spec.color)
    destination = task.canonical_destination(spec)
    return TaskSpec(
        category=category,
        color=spec.color,
        count=spec.count,
        objects=(phrase,),
        destination=destination,
    )


def fixed_destination(task: PlanningTask, spec: TaskSpec) -> str | None:
    """The canonical destination of a task whose destination is fixed (``task.destination``,
    called by one of ``task.destination_kinds``, coloured only by one of
    ``task.destination_colours``), or ``None`` for a task without one.

    Raises:
        PlanningError: the spec's destination is not the task's.
    """
    category = spec.category
    if task.destination is None:
        if spec.destination is not None:
            raise PlanningError(f"A {category.value} task has no destination.")
        return None
    dest = _read_phrase(spec.destination or "")
    if (
        dest.kind not in task.destination_kinds
        or dest.other
        or any(c not in task.destination_colours for c in dest.colors)
    ):
        raise PlanningError(
            f"A {category.value} task's destination is the {task.destination}, not "
            f"{spec.destination!r}."
        )
    return task.destination


def perceived_destination(spec: TaskSpec) -> str:
    """The canonical destination of a task that puts its object on another perceived one,
    named by one colour other than the object's (``"green cube"``).

    Raises:
        PlanningError: the destination is no graspable object, has no single colour, or has
            the object's colour.
    """
    dest = _read_phrase(spec.destination or "")
    colours = list(dict.fromkeys(dest.colors))
    if dest.kind not in GRASPABLE or dest.noun is None or dest.other or len(colours) != 1:
        raise PlanningError(
            "A place_on task puts the object on another block named by its colour, e.g. "
            f"'green cube', not {spec.destination!r}."
        )
    if colours[0] == spec.color:
        raise PlanningError(
            f"The object and the block it goes on are both {spec.color}; name two "
            f"colours, or say 'stack 2 {spec.color} blocks'."
        )
    return object_phrase(dest.kind, dest.noun, colours[0])
