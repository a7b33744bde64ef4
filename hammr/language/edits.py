"""Edit requests in words -> edit operations, by rules.

:func:`parse_edits` reads "raise the approach height by 2 cm and skip step 9" into
:data:`EditOp` values. It never guesses: a request it cannot read raises
:class:`EditNotUnderstood` (so a language model may be asked), one it reads but must refuse
raises the plain :class:`~hammr.errors.EditError`.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from hammr.errors import EditError
from hammr.language.vocabulary import _NUMBER_WORDS, _ORDINALS, check_text
from hammr.plan import Parameter, format_quantity
from hammr.tasks import registry

__all__ = [
    "EditNotUnderstood",
    "EditOp",
    "ParameterEdit",
    "StepEdit",
    "known_parameter_aliases",
    "parse_edits",
]

_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "m/s": 1.0, "cm/s": 0.01, "mm/s": 0.001}
"""Each unit an edit may give a value in -> its factor to SI (metres, or metres per second)."""
Unit = Literal["m", "cm", "mm", "m/s", "cm/s", "mm/s"]


class EditNotUnderstood(EditError):
    """The rules could not read the edit request at all (a language model may be asked)."""


class ParameterEdit(BaseModel):
    """Change one parameter: set it to ``value`` or move it up or down by ``value``.

    ``value`` is in ``unit`` (a length in m, cm or mm; a speed in m/s, cm/s or mm/s), finite
    and not negative.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["parameter"] = "parameter"
    parameter: str = Field(min_length=1)
    op: Literal["set", "increase", "decrease"]
    value: float = Field(ge=0, allow_inf_nan=False)
    unit: Unit = "m"

    @property
    def metres(self) -> float:
        """``value`` converted to SI: metres, or metres per second for a speed."""
        return self.value * _UNITS[self.unit]

    @property
    def dimension(self) -> Literal["m", "m/s"]:
        """What ``unit`` measures: ``"m"`` (a length) or ``"m/s"`` (a speed)."""
        return "m/s" if self.unit.endswith("/s") else "m"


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


# ============================================================================ edits
def _parameter_aliases() -> dict[str, tuple[str, ...]]:
    """Parameter name -> the phrases an edit may name it by, from every registered task."""
    aliases: dict[str, tuple[str, ...]] = {}
    for task in registry.all_tasks():
        for spec in task.parameters:
            known = aliases.get(spec.name, ())
            aliases[spec.name] = known + tuple(a for a in spec.aliases if a not in known)
    return aliases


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

_UNIT_WORDS: dict[str, Unit] = {
    "mpers": "m/s",
    "cmpers": "cm/s",
    "mmpers": "mm/s",
    "m/s": "m/s",
    "cm/s": "cm/s",
    "mm/s": "mm/s",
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


_PER_SECOND = re.compile(
    r"\b(m|cm|mm|metres?|meters?|centimetres?|centimeters?|millimetres?|millimeters?)"
    r"\s*(?:/\s*s|per\s+second|per\s+sec|a\s+second)\b"
)
"""A speed unit in words ("cm/s", "centimetres per second"), rewritten as one word before the
punctuation is dropped ("cmpers")."""


def _edit_words(text: str) -> str:
    text = text.lower().replace("\u2019", "'").replace("_", " ")
    text = _PER_SECOND.sub(lambda m: f"{_UNIT_WORDS[m.group(1)]}pers", text).replace("/", "")
    text = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", text)
    text = re.sub(r"[^a-z0-9.+=,;\-\s]", " ", text)
    for word, number in {**_NUMBER_WORDS, **_ORDINALS}.items():
        text = re.sub(rf"\b{word}\b", str(number), text)
    return " ".join(text.split())


def _clauses(text: str) -> list[str]:
    parts = re.split(r",|;|\band\b|\bthen\b|\balso\b|\bplus\b", text)
    return [p.strip(" .") for p in parts if p.strip(" .")]


def _alias_pattern(names: tuple[str, ...]) -> tuple[re.Pattern[str], dict[str, str]]:
    """One regex matching any parameter phrase (longest first), and phrase -> name."""
    return _alias_pattern_of(names, registry.generation())


@functools.lru_cache(maxsize=64)
def _alias_pattern_of(
    names: tuple[str, ...], generation: int
) -> tuple[re.Pattern[str], dict[str, str]]:
    phrases = {alias: name for name, group in _parameter_aliases().items() for alias in group}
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


def parse_edits(
    text: object, parameter_names: Iterable[str] | Mapping[str, Parameter]
) -> list[ParameterEdit | StepEdit]:
    """Read an edit request into edit operations, in the order given.

    ``parameter_names`` are the parameters of the plan being edited (names, or the plan's
    ``parameters``); parameters may be named in natural words ("approach height", "grasp",
    "drop"). Values need a unit (m, cm, mm), except that when the plan's parameters are given
    a bare number is read in the unit the plan displays for that parameter (m, and the cm or
    mm shown beside it) if exactly one of those units puts the result inside its range
    ("grasp offset 0.025" where the grasp offset is 0.015 m (1.5 cm) in 0.01-0.03 m: metres);
    otherwise it is refused with the unit to use. Step numbers refer to the plan as it was
    shown, before this edit.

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
    request = check_text(text, "edit request", EditError, _EDIT_EXAMPLES)
    shown = parameter_names if isinstance(parameter_names, Mapping) else None
    names = list(parameter_names)
    ops: list[ParameterEdit | StepEdit] = []
    pending: list[str] = []
    pending_direction: Literal["increase", "decrease"] | None = None
    last_structural: str | None = None
    for clause in _clauses(_edit_words(request)):
        op, pending, pending_direction, last_structural = _parse_clause(
            clause, names, pending, pending_direction, last_structural, request, shown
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
    shown: Mapping[str, Parameter] | None = None,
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
            raise _unread(clause, request)
        return [], pending, pending_direction, last_structural
    if len(quantities) > 1:
        raise EditError(f"Give one value per parameter ({clause!r}). {_EDIT_EXAMPLES}")
    before = rest[: quantities[0].start()].split()
    if set(before) - _FILLER - _SET - _INCREASE - _DECREASE - _LIST_WORDS - {"_"}:
        # "make it gentler on the approach and set ... to 5 cm": words the rules cannot read
        # stand between the parameter and its value.
        raise _unread(clause, request)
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
    number, given_unit = quantities[0].group(1), quantities[0].group(2)
    unit_word = given_unit or ""
    if given_unit is None and shown is None:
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
    if given_unit is None:
        assert shown is not None
        unit = _shown_unit(targets, op, value, number, clause, shown)
    else:
        unit = _UNIT_WORDS[given_unit]
    edits = [ParameterEdit(parameter=p, op=op, value=value, unit=unit) for p in targets]
    return list(edits), [], None, None


def _displayed_units(parameter: Parameter) -> list[Unit]:
    """The units a plan shows for ``parameter``: its own (m, m/s) and the cm / mm (cm/s,
    mm/s) beside it."""
    units: list[Unit] = [parameter.unit]
    for x in (parameter.value, parameter.min, parameter.max, parameter.default):
        word = _UNIT_WORDS[format_quantity(x, parameter.unit).split()[-1]]
        if word not in units:
            units.append(word)
    return units


def _shown_unit(
    targets: Sequence[str],
    op: Literal["set", "increase", "decrease"],
    value: float,
    number: str,
    clause: str,
    shown: Mapping[str, Parameter],
) -> Unit:
    """The one displayed unit in which a bare ``value`` keeps every target inside its range."""
    fits: set[Unit] | None = None
    offered: list[str] = []
    for name in targets:
        p = shown[name]
        ok: set[Unit] = set()
        for u in _displayed_units(p):
            metres = value * _UNITS[u]
            new = {"set": metres, "increase": p.value + metres, "decrease": p.value - metres}[op]
            if p.min - 1e-12 <= round(new, 9) <= p.max + 1e-12:
                ok.add(u)
            if u not in offered:
                offered.append(u)
        fits = ok if fits is None else fits & ok
    choices = sorted(fits or set(), key=lambda u: _UNITS[u], reverse=True)
    if len(choices) == 1:
        return choices[0]
    first = targets[0].replace("_", " ")
    p = shown[targets[0]]
    what = (
        f"both {number} {choices[0]} and {number} {choices[1]} fit its range"
        if choices
        else f"{number} fits its range ({p.describe_range()}) in none of {', '.join(offered)}"
    )
    raise EditError(
        f"Give a unit with {number} in {clause!r}: the plan shows {first} in "
        f"{' and '.join(offered)}, and {what}; say the unit: "
        + " or ".join(f"'{number} {u}'" for u in offered)
        + ". The plan is unchanged."
    )


def _unread(clause: str, request: str) -> EditNotUnderstood:
    """The error for a clause the rules cannot read; the request is named only when the clause
    is a part of it."""
    where = "" if clause == " ".join(_clauses(_edit_words(request))) else f" in {request!r}"
    return EditNotUnderstood(f"Could not read {clause!r}{where}. {_EDIT_EXAMPLES}")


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
    return _parameter_aliases()
