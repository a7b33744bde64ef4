"""Derive, don't trust: a plan is accepted only if the templates rebuild it exactly.

A :class:`~hammr.plan.Plan` is data; data from outside (a JSON file, a language model, a
client) is never believed about its own safety. :func:`derive` rebuilds the plan from what a
person chose, and only that: its task spec (category, colour, count, phrases), and its edit
history, whose recorded operations are replayed on the template's plan. Risk, risk reason,
steps, the parameters each step binds, gripper states, parameter ranges, defaults and values,
and the history's change lines all come out of the templates, never out of the plan given.
The history's request lines are re-read by the edit rules (:mod:`.history`): a request the
rules read must read as the operations recorded, and the "Read by" line of the command is
written here from whether the rules read it. Who read the command and each edit is
``"rules"`` or a model named by a model name, one token (:mod:`hammr.language.readers`).
The only text a plan may carry that the templates did not
write is a reworded step justification (see :func:`hammr.planner.Planner`'s
``llm_justifications``), and only one held to :mod:`hammr.templates.wording`: one line, no
numbers, naming every parameter its step uses.

The approval gate calls :func:`derive` before any approver sees a plan, and the Motion agent
calls it again on the sealed plan before it moves.
"""

from __future__ import annotations

import json
import re
from typing import Any

from pydantic import TypeAdapter, ValidationError

from hammr.approval.history import (
    check_changes,
    check_number,
    check_request,
    names_a_model,
)
from hammr.colors import canonical_color
from hammr.errors import ApprovalError, HammrError
from hammr.language import (
    CommandNotUnderstood,
    EditOp,
    ParameterEdit,
    StepEdit,
    TaskSpec,
    canonical_spec,
    parse_command,
)
from hammr.language.readers import is_reader
from hammr.plan import Plan, Revision, Step
from hammr.templates import build_plan
from hammr.templates.wording import wording_problem

__all__ = ["derive", "names_its_parameters"]

_OPS: TypeAdapter[ParameterEdit | StepEdit] = TypeAdapter(EditOp)
_SPEC_FIELDS = ("category", "color", "count", "objects", "destination")


def names_its_parameters(step: Step, text: object) -> bool:
    """Whether ``text`` may stand as ``step``'s justification: one line of printable text, no
    numbers, naming every parameter the step uses (``approach_height`` or ``approach
    height``); see :mod:`hammr.templates.wording`."""
    return wording_problem(text, step.parameters) is None


def derive(plan: object) -> Plan:
    """The plan the templates build from ``plan``'s spec and replayed edits.

    Returns:
        A new Plan, equal in content to ``plan`` (reworded justifications kept), built by
        hammr's own code; nobody else holds it.

    Raises:
        ApprovalError: ``plan`` is not a Plan, or differs in anything from what its spec and
            edits build (risk, steps, ranges, values, history); an edit's request reads
            otherwise than its recorded operations, or its entries are out of order; the
            message names the first difference. Nothing may be shown for approval or
            executed.
    """
    given = _copy(plan)
    spec, by_rules = _spec(given)
    metadata = _with_reader(_metadata(plan), by_rules)
    try:
        built = build_plan(given.command, spec)
    except (HammrError, ValidationError) as exc:
        raise _refuse(f"its task spec builds no valid plan ({_first_line(exc)})") from None
    for revision in given.history:
        check_number(built, revision, _refuse)
        if not is_reader(revision.interpreted_by):  # never replayed as read by free text
            check_request(built, revision, _refuse)
            raise _refuse(f"edit v{revision.version} names no reader")  # pragma: no cover
        replayed = _replay(built, revision)
        check_changes(revision, replayed.history[-1], _refuse)
        check_request(built, revision, _refuse)
        built = replayed
    steps = _check_same(given, built)
    data = {name: getattr(built, name) for name in Plan.model_fields}
    data.update(steps=steps, digest="", metadata=metadata)
    derived = Plan(**data)
    if derived.digest != given.digest:  # pragma: no cover - every field was compared above
        raise _refuse("its digest differs from the rebuilt plan's")
    return derived


# ------------------------------------------------------------------------ steps
def _copy(plan: object) -> Plan:
    """An independent Plan parsed from ``plan``'s JSON (none of the caller's objects)."""
    if type(plan) is not Plan:
        raise ApprovalError(
            f"Approval and execution need a Plan from hammr.planner.Planner, not "
            f"{type(plan).__name__}. Nothing will execute."
        )
    try:
        blob = Plan.model_dump_json(plan, exclude={"metadata"})
        return Plan.model_validate_json(blob)
    except (ValidationError, ValueError, TypeError, AttributeError) as exc:
        raise _refuse(f"its content is not a valid plan ({_first_line(exc)})") from None


def _spec(given: Plan) -> tuple[TaskSpec, bool]:
    """The plan's task spec, and whether the rules read its command (else a model did)."""
    raw = {name: getattr(given, name) for name in _SPEC_FIELDS}
    try:
        spec = canonical_spec(TaskSpec(**raw))
    except (HammrError, ValidationError) as exc:
        raise _refuse(f"its task spec is not one hammr supports ({_first_line(exc)})") from None
    if spec.model_dump() != TaskSpec(**raw).model_dump():
        raise _refuse("its task spec is not in canonical form")
    try:
        read = canonical_spec(parse_command(given.command))
    except CommandNotUnderstood:
        # Words only a language model read: the spec stands, but never against a colour the
        # command itself names (the approver reads the command).
        _check_colours(given.command, spec)
        return spec, False
    except HammrError as exc:
        raise _refuse(f"its command is one the rules refuse ({_first_line(exc)})") from None
    if read.model_dump() != spec.model_dump():
        raise _refuse(
            f"its command {given.command!r} asks for {_describe(read)}, but the plan is for "
            f"{_describe(spec)}"
        )
    return spec, True


def _with_reader(metadata: dict[str, Any], by_rules: bool) -> dict[str, Any]:
    """``metadata`` with the reader of the command written by hammr: the "Read by" line an
    approver is shown (``metadata["interpreted_by"]``) is ``"rules"`` when the rules read the
    command, else the model the plan names (``"llm:<model>"``), or ``"llm:unknown"`` (the
    Planner's words for a model it could not name) when it names none.

    Raises:
        ApprovalError: the plan's metadata names a reader that is neither ``"rules"`` nor a
            model named by a model name (:mod:`hammr.language.readers`): free text is never
            shown as who read the command.
    """
    shown = metadata.get("interpreted_by")
    if "interpreted_by" in metadata and not is_reader(shown):
        raise _refuse(
            f"it says its command was read by {shown!r}, which is neither 'rules' nor a model "
            "named as hammr names one ('llm:<model>', the model a token of letters, digits "
            "and . _ - / : @)"
        )
    if by_rules:
        reader = "rules"
    elif names_a_model(shown):
        reader = str(shown)
    else:
        reader = "llm:unknown"
    return {**metadata, "interpreted_by": reader}


def _replay(built: Plan, revision: Revision) -> Plan:
    from hammr.planner import apply_edits  # the planner's own edit engine

    version = revision.version
    if not revision.ops:
        raise _refuse(f"edit v{version} ({revision.request!r}) has no recorded operations")
    try:
        ops = [_OPS.validate_python(op.model_dump(exclude_none=True)) for op in revision.ops]
        return apply_edits(
            built, ops, request=revision.request, interpreted_by=revision.interpreted_by
        )
    except (HammrError, ValidationError) as exc:
        raise _refuse(
            f"its edit v{version} ({revision.request!r}) does not replay: {_first_line(exc)}"
        ) from None


def _check_same(given: Plan, built: Plan) -> tuple[Step, ...]:
    """Refuse the first difference; returns the steps with accepted justifications."""
    if given.risk is not built.risk or given.risk_reason != built.risk_reason:
        raise _refuse(
            f"it says risk {given.risk.name}, but its task is {built.risk.name} risk "
            f"({built.risk_reason})"
        )
    if given.task != built.task:
        raise _refuse(f"it names task {given.task}, but its spec is task {built.task}")
    _check_parameters(given, built)
    if len(given.steps) != len(built.steps):
        raise _refuse(
            f"it has {len(given.steps)} steps, but its spec and edits build {len(built.steps)}"
        )
    steps = []
    for mine, theirs in zip(built.steps, given.steps, strict=True):
        a = mine.model_dump(mode="json", exclude={"justification"})
        b = theirs.model_dump(mode="json", exclude={"justification"})
        if a != b:
            field = next(k for k in a if a[k] != b.get(k))
            raise _refuse(
                f"its step {mine.index} has {field} = {b.get(field)!r}, but the template "
                f"builds {a[field]!r}"
            )
        problem = None
        if theirs.justification != mine.justification:
            problem = wording_problem(theirs.justification, mine.parameters)
        if problem is not None:
            raise _refuse(f"step {mine.index}'s reworded justification {problem}")
        steps.append(mine.model_copy(update={"justification": theirs.justification}))
    a = built.model_dump(mode="json", exclude={"steps", "metadata", "digest"})
    b = given.model_dump(mode="json", exclude={"steps", "metadata", "digest"})
    for key in a:
        if a[key] != b[key]:
            raise _refuse(f"its {key} differs from what its spec and edits build")
    return tuple(steps)


def _check_parameters(given: Plan, built: Plan) -> None:
    if list(given.parameters) != list(built.parameters):
        raise _refuse(
            f"it has parameters {sorted(given.parameters)}, but its task has "
            f"{sorted(built.parameters)}"
        )
    for name, mine in built.parameters.items():
        theirs = given.parameters[name]
        if (theirs.min, theirs.max, theirs.default) != (mine.min, mine.max, mine.default):
            raise _refuse(
                f"its {name} range is {theirs.min:g}-{theirs.max:g} m (default "
                f"{theirs.default:g}), but the template allows {mine.min:g}-{mine.max:g} m "
                f"(default {mine.default:g})"
            )
        if theirs.value != mine.value:
            raise _refuse(
                f"its {name} is {theirs.value:g} m, but its recorded edits give {mine.value:g} m"
            )
        if theirs.model_dump() != mine.model_dump():
            raise _refuse(f"its {name} description differs from the template's")


def _metadata(given: object) -> dict[str, Any]:
    """The plan's metadata as plain JSON data (it is outside the digest: informational)."""
    try:
        value = json.loads(json.dumps(dict(getattr(given, "metadata", {}))))
    except (TypeError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def _check_colours(command: str, spec: TaskSpec) -> None:
    """Refuse a spec that acts on none of the colours its command names, or on another."""
    named = {c for w in re.findall(r"[a-z]+", command.lower()) if (c := canonical_color(w))}
    phrases = " ".join([*spec.objects, spec.destination or ""]).lower()
    in_spec = {c for w in re.findall(r"[a-z]+", phrases) if (c := canonical_color(w))}
    if spec.color is not None:
        in_spec.add(spec.color)
    if named - in_spec or (in_spec and named and not in_spec & named):
        raise _refuse(
            f"its command {command!r} names {', '.join(sorted(named))}, but the plan acts on "
            f"{_describe(spec)}"
        )


def _describe(spec: TaskSpec) -> str:
    count = f"{spec.count} x " if spec.count > 1 else ""
    where = f" -> {spec.destination}" if spec.destination else ""
    return f"{spec.category.value} {count}{spec.objects[0]}{where}"


def _first_line(exc: BaseException) -> str:
    if isinstance(exc, ValidationError):
        errors = exc.errors()
        return str(errors[0]["msg"]) if errors else "invalid"
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def _refuse(why: str) -> ApprovalError:
    return ApprovalError(
        f"This plan is not what hammr's templates build: {why}. It is refused before anyone "
        "is asked; make it with Planner.plan and change it only with Planner.edit."
    )
