"""What a model may say: the strict reply schemas (sent as ``response_format``) and their reading.

Every reply is parsed here as strict JSON (no duplicate keys, no NaN, no extra fields, no
coercion) and validated against its schema; anything else raises the caller's error type
(:class:`~hammr.errors.PlanningError` or :class:`~hammr.errors.EditError`) with a sentence
that says what was wrong.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from typing import Any, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hammr.colors import COLOR_NAMES
from hammr.errors import EditError, PlanningError
from hammr.tasks import registry
from hammr.templates.wording import MAX_WORDING

__all__ = [
    "MAX_EDITS",
    "MAX_JUSTIFICATION_CHARS",
    "CommandReply",
    "EditReply",
    "ParameterEditReply",
    "StepEditReply",
    "StepWording",
    "WordingReply",
]

MAX_JUSTIFICATION_CHARS = MAX_WORDING
"""Longest step justification a model may word, characters (:mod:`hammr.templates.wording`)."""

MAX_EDITS = 8
"""Most structured edits accepted from one free-form edit request."""

_WORD = re.compile(r"^[a-z][a-z' -]{0,39}$")
"""An object or destination phrase: lower-case letters, spaces, hyphens; no digits or signs."""

_Error = TypeVar("_Error", PlanningError, EditError)


# --- the wire schemas: what a model may say (sent as response_format, validated here) -------


class _Reply(BaseModel):
    """Strict base: no extra keys, no type coercion, no NaN."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


def _check_word(value: str | None) -> str | None:
    if value is not None and not _WORD.match(value):
        raise ValueError(
            "must be a short lower-case phrase such as 'red cube' or 'bin' (letters and spaces "
            "only, no numbers or coordinates)"
        )
    return value


def _color_enum(schema: dict[str, Any]) -> None:
    """Offer the 20 colour names as the string branch's enum in the JSON schema."""
    for branch in schema.get("anyOf", []):
        if branch.get("type") == "string":
            branch["enum"] = list(COLOR_NAMES)


def _kind_enum(schema: dict[str, Any]) -> None:
    """Offer the registered tasks' kinds as the string branch's enum in the JSON schema."""
    for branch in schema.get("anyOf", []):
        if branch.get("type") == "string":
            branch["enum"] = [task.category.value for task in registry.all_tasks()]


class CommandReply(_Reply):
    """A command's task, as a model must state it (``category: null`` = no supported task)."""

    category: str | None = Field(json_schema_extra=_kind_enum)
    color: str | None = Field(json_schema_extra=_color_enum)
    count: int = Field(ge=1, le=4)
    objects: list[str] = Field(min_length=1, max_length=4)
    destination: str | None

    @field_validator("category")
    @classmethod
    def _registered_kind(cls, value: str | None) -> str | None:
        kinds = [task.category.value for task in registry.all_tasks()]
        if value is not None and value not in kinds:
            raise ValueError(f"must be one of {', '.join(kinds)}, or null")
        return value

    @field_validator("color")
    @classmethod
    def _known_color(cls, value: str | None) -> str | None:
        if value is not None and value not in COLOR_NAMES:
            raise ValueError(f"must be one of the 20 colours {', '.join(COLOR_NAMES)}, or null")
        return value

    @field_validator("objects")
    @classmethod
    def _object_words(cls, value: list[str]) -> list[str]:
        for word in value:
            _check_word(word)
        return value

    @field_validator("destination")
    @classmethod
    def _destination_word(cls, value: str | None) -> str | None:
        return _check_word(value)


class ParameterEditReply(_Reply):
    """Change one named plan parameter by or to a value in metres, centimetres or millimetres
    (a speed: m/s, cm/s or mm/s)."""

    kind: Literal["parameter"]
    parameter: str = Field(min_length=1, max_length=64)
    op: Literal["set", "increase", "decrease"]
    value: float = Field(ge=0.0)
    unit: Literal["m", "cm", "mm", "m/s", "cm/s", "mm/s"]


class StepEditReply(_Reply):
    """Remove a step, or reset parameters (of one step; of the whole plan when ``step`` is null)."""

    kind: Literal["step"]
    op: Literal["remove", "reset_parameters"]
    step: int | None = Field(ge=1)


class EditReply(_Reply):
    """The structured edits one free-form request asks for (empty = none the model could map)."""

    edits: list[ParameterEditReply | StepEditReply] = Field(max_length=MAX_EDITS)


class StepWording(_Reply):
    """New wording of one step's justification."""

    step: int = Field(ge=1)
    text: str = Field(min_length=1, max_length=MAX_JUSTIFICATION_CHARS)

    @field_validator("text")
    @classmethod
    def _plain_text(cls, value: str) -> str:
        if value != value.strip() or any(not ch.isprintable() for ch in value):
            raise ValueError("must be one line of printable text without surrounding spaces")
        if any(ch.isdigit() for ch in value):
            raise ValueError(
                "must not contain numbers: the parameter table shows the values, the wording "
                "only says why"
            )
        return value


class WordingReply(_Reply):
    """New wording for some or all steps."""

    justifications: list[StepWording] = Field(max_length=64)


_ReplyT = TypeVar("_ReplyT", bound=_Reply)


# --- reading the reply ----------------------------------------------------------------------

_FENCE = re.compile(r"^```(?:json)?\s*\n(?P<body>.*)\n```$", re.DOTALL)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number hammr accepts")


def _no_duplicate_keys(pairs: Sequence[tuple[str, Any]]) -> dict[str, Any]:
    result: dict[str, Any] = {}
    for key, value in pairs:
        if key in result:
            raise ValueError(f"the key {key!r} appears twice")
        result[key] = value
    return result


def _parse_reply(content: str, schema: type[_ReplyT], model: str, error: type[_Error]) -> _ReplyT:
    fenced = _FENCE.match(content)
    if fenced:
        content = fenced.group("body").strip()
    try:
        data = json.loads(
            content, parse_constant=_reject_constant, object_pairs_hook=_no_duplicate_keys
        )
    except ValueError as exc:
        raise error(
            f"The model {model!r} did not reply with valid JSON ({exc}); the reply began "
            f"{content[:80]!r}."
        ) from None
    if not isinstance(data, dict):
        raise error(
            f"The model {model!r} replied with JSON {type(data).__name__}; hammr needs one JSON "
            f"object with the keys {', '.join(schema.model_fields)}."
        )
    try:
        return schema.model_validate(data)
    except ValidationError as exc:
        raise error(f"The model {model!r} gave an invalid reply: {_first_problem(exc)}.") from None


def _first_problem(exc: ValidationError) -> str:
    problems = []
    for item in exc.errors()[:3]:
        where = ".".join(str(part) for part in item["loc"]) or "reply"
        if item["type"] == "extra_forbidden":
            problems.append(f"the key {where!r} is not allowed")
            continue
        message = str(item["msg"]).removeprefix("Value error, ")
        problems.append(f"{where}: {message[0].lower()}{message[1:]}" if message else where)
    more = len(exc.errors()) - len(problems)
    return "; ".join(problems) + (f" (and {more} more)" if more > 0 else "")
