"""The Planner: words -> an explainable :class:`~hammr.plan.Plan`, and edits in words.

Rules first (:mod:`hammr.language`), then the category's template (:mod:`hammr.templates`).
A language model is consulted only when one is configured and the rules did not know some
words (never for a part the rules refuse); it may only choose among the plans the rules can
build that keep what the rules did understand (colours, objects, count). Whatever it returns
goes through the same validation, and the risk always comes from the rules. The Planner is
given no robot backend and cannot act on a robot.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

from pydantic import TypeAdapter, ValidationError

from hammr.errors import EditError, InvalidInputError, PlanningError
from hammr.language import (
    CommandNotUnderstood,
    EditNotUnderstood,
    EditOp,
    ParameterEdit,
    Reading,
    StepEdit,
    TaskSpec,
    canonical_spec,
    parse_command,
    parse_edits,
)
from hammr.language.readers import is_reader, model_reader
from hammr.plan import Parameter, Plan, RecordedOp, Revision, Step, format_quantity
from hammr.templates import build_plan, check_sequence, justify_steps
from hammr.templates.wording import wording_problem

__all__ = ["Interpreter", "Planner", "apply_edits"]

_EDIT_LIST: TypeAdapter[list[ParameterEdit | StepEdit]] = TypeAdapter(list[EditOp])


@runtime_checkable
class Interpreter(Protocol):
    """What the Planner asks of a language-model interpreter (``hammr.llm.LLMInterpreter``).

    Each method returns its result and a record of the call (a pydantic model or dataclass
    with ``model``, ``prompt_tokens``, ``completion_tokens``, ``latency_s``).
    """

    def interpret_command(self, command: str) -> tuple[TaskSpec, Any]: ...

    def interpret_edit(self, text: str, plan: Plan) -> tuple[list[Any], Any]: ...

    def word_justifications(self, plan: Plan) -> tuple[dict[int, str], Any]: ...


class Planner:
    """Turns commands into plans and edit requests into new plans.

    Args:
        llm: a litellm model name (e.g. ``"gpt-5-mini"``) to consult when the rules do not
            understand a command or edit; ``None`` (default) uses the rules only.
        llm_options: extra options for the language-model interpreter.
        llm_justifications: let the language model reword step justifications (text only;
            a rewording that drops a step's parameter names is not used; if the call fails or
            the reply is invalid, the template wording stays and
            ``plan.metadata["justifications_error"]`` says why).
        interpreter: bring your own interpreter object instead of ``llm`` (see
            :class:`Interpreter`).
    """

    def __init__(
        self,
        *,
        llm: str | None = None,
        llm_options: Mapping[str, Any] | None = None,
        llm_justifications: bool = False,
        interpreter: Interpreter | None = None,
    ) -> None:
        if llm is not None and (not isinstance(llm, str) or not llm.strip()):
            raise InvalidInputError("llm must be a non-empty model name such as 'gpt-5-mini'.")
        if llm is not None and interpreter is not None:
            raise InvalidInputError("Give either llm= or interpreter=, not both.")
        if llm_options is not None and (llm is None or not isinstance(llm_options, Mapping)):
            raise InvalidInputError("llm_options must be a mapping and needs llm= as well.")
        if not isinstance(llm_justifications, bool):
            raise InvalidInputError("llm_justifications must be True or False.")
        if llm is not None:
            from hammr.llm import LLMInterpreter

            interpreter = LLMInterpreter(model=llm, options=llm_options)
        if interpreter is not None:
            for method in ("interpret_command", "interpret_edit", "word_justifications"):
                if not callable(getattr(interpreter, method, None)):
                    raise InvalidInputError(f"The interpreter has no method {method}().")
        if llm_justifications and interpreter is None:
            raise InvalidInputError("llm_justifications=True needs llm= or interpreter=.")
        self._interpreter = interpreter
        self._llm_justifications = llm_justifications

    @property
    def interpreter(self) -> Interpreter | None:
        """The language-model interpreter, or ``None`` for rules only."""
        return self._interpreter

    # -------------------------------------------------------------------- plan
    def plan(self, command: str) -> Plan:
        """Make the plan for ``command``; it awaits approval.

        Raises:
            PlanningError: the command is not understood, ambiguous or unsupported (the
                message says what and lists what is supported).
        """
        calls: list[dict[str, Any]] = []
        try:
            spec = parse_command(command)
            source = "rules"
        except CommandNotUnderstood as not_understood:
            if self._interpreter is None:
                raise
            spec, call = self._interpreter.interpret_command(command.strip())
            calls.append(_call_record(call, "interpret_command"))
            source = model_reader(calls[-1].get("model", "unknown"), PlanningError)
            try:
                spec = canonical_spec(spec)
            except PlanningError as exc:
                raise PlanningError(
                    f"The language model read {command!r} as something unsupported: {exc}"
                ) from None
            _check_choice(command, spec, not_understood.reading)
        spec = canonical_spec(spec)
        metadata: dict[str, Any] = {"interpreted_by": source, "llm_calls": calls}
        plan = build_plan(command.strip(), spec, metadata=metadata)
        return self._reword(plan)

    # -------------------------------------------------------------------- edit
    def edit(self, plan: Plan, text: str) -> Plan:
        """Apply an edit request in words; returns a new plan (new version, new digest).

        Raises:
            EditError: the request is not understood or invalid (out of range, wrong unit,
                breaks a dependency); the given plan is unchanged.
        """
        _check_plan(plan)
        try:
            ops: list[ParameterEdit | StepEdit] = parse_edits(text, plan.parameters)
            source = "rules"
            calls: list[dict[str, Any]] = []
        except ValidationError as exc:  # a number the edit schema refuses ("remove step 0")
            raise EditError(
                f"{text!r} is not a valid edit: {exc.errors()[0]['msg']}; steps are numbered "
                f"from 1 to {len(plan.steps)}. The plan is unchanged."
            ) from None
        except EditNotUnderstood:
            if self._interpreter is None:
                raise
            raw_ops, call = self._interpreter.interpret_edit(text.strip(), plan)
            calls = [_call_record(call, "interpret_edit")]
            source = model_reader(calls[0].get("model", "unknown"), EditError)
            try:
                ops = _EDIT_LIST.validate_python(list(raw_ops))
            except (ValidationError, TypeError) as exc:
                raise EditError(
                    f"The language model's reading of {text!r} is not a valid edit: {exc}"
                ) from None
        edited = apply_edits(plan, ops, request=text.strip(), interpreted_by=source)
        if calls:
            edited = _with_calls(edited, calls)
        return self._reword(edited)

    # --------------------------------------------------------------- rewording
    def _reword(self, plan: Plan) -> Plan:
        if not self._llm_justifications or self._interpreter is None:
            return plan
        try:
            wording, call = self._interpreter.word_justifications(plan)
        except (PlanningError, EditError) as exc:
            # Wording is optional text: a failed call or an invalid reply keeps the
            # template wording, and the reason is kept outside the digest.
            meta = dict(plan.metadata)
            meta["justifications_reworded"] = []
            meta["justifications_refused"] = []
            meta["justifications_error"] = f"{type(exc).__name__}: {exc}"
            return _rebuild(plan, metadata=meta)
        record = _call_record(call, "word_justifications")
        steps = list(plan.steps)
        used: list[int] = []
        refused: list[int] = []
        if isinstance(wording, Mapping):
            for index, text in wording.items():
                if not isinstance(index, int) or not 1 <= index <= len(steps):
                    continue
                step = steps[index - 1]
                if _acceptable_wording(step, text):
                    steps[index - 1] = step.model_copy(update={"justification": text.strip()})
                    used.append(index)
                else:
                    refused.append(index)
        reworded = _rebuild(plan, steps=tuple(steps))
        meta = dict(reworded.metadata)
        meta["llm_calls"] = [*meta.get("llm_calls", []), record]
        meta["justifications_reworded"] = sorted(used)
        meta["justifications_refused"] = sorted(refused)
        return _rebuild(reworded, metadata=meta)


# ====================================================================== edit engine
def apply_edits(
    plan: Plan,
    ops: Sequence[ParameterEdit | StepEdit],
    *,
    request: str,
    interpreted_by: str = "rules",
) -> Plan:
    """Apply validated edit operations to ``plan`` all at once, or none of them.

    Step numbers in ``ops`` refer to ``plan`` as given. Returns a new plan whose version is
    one higher and whose history records ``request`` and every change.

    Raises:
        EditError: an operation is invalid (unknown parameter, out of range, no such step,
            breaks a dependency), or ``interpreted_by`` is neither ``"rules"`` nor
            ``"llm:<model name>"`` (:mod:`hammr.language.readers`); ``plan`` is unchanged.
    """
    _check_plan(plan)
    if not ops:
        raise EditError("No edit to apply; the plan is unchanged.")
    if not is_reader(interpreted_by):
        raise EditError(
            f"An edit is read by 'rules' or by a model named 'llm:<model>' (a model name: "
            f"letters, digits and . _ - / : @), not {interpreted_by!r}; the plan is unchanged."
        )
    spec = _spec_of(plan)
    values = {name: p.value for name, p in plan.parameters.items()}
    removed: list[int] = []
    changes: list[str] = []
    n = len(plan.steps)
    for op in ops:
        if isinstance(op, ParameterEdit):
            changes.append(_apply_parameter(plan, values, op))
        elif isinstance(op, StepEdit):
            if op.step is not None and not 1 <= op.step <= n:
                raise EditError(
                    f"The plan has steps 1-{n}; there is no step {op.step}. The plan is unchanged."
                )
            if op.op == "remove":
                if op.step is None:
                    raise EditError("Say which step to remove, e.g. 'remove step 3'.")
                if op.step in removed:
                    raise EditError(f"Step {op.step} is removed twice in one request.")
                removed.append(op.step)
                old = plan.steps[op.step - 1]
                changes.append(f"removed step {op.step} ({old.primitive.value})")
            else:
                changes.append(_reset(plan, values, op.step))
        else:
            raise EditError(f"Unknown edit operation {op!r}; the plan is unchanged.")
    kept = [s for s in plan.steps if s.index not in removed]
    if not kept:
        raise EditError("An edit cannot remove every step; the plan is unchanged.")
    parameters = {
        name: p.model_copy(update={"value": values[name]}) for name, p in plan.parameters.items()
    }
    steps = justify_steps(spec, kept, parameters)
    if removed:
        try:
            check_sequence(spec, steps)
        except EditError as exc:
            which = ", ".join(str(i) for i in sorted(removed))
            raise EditError(
                f"Step {which} cannot be removed: after removing it, {exc}. The plan is unchanged."
            ) from None
    revision = Revision(
        version=plan.version + 1,
        request=request,
        changes=tuple(changes),
        interpreted_by=interpreted_by,
        ops=tuple(RecordedOp.model_validate(op.model_dump()) for op in ops),
    )
    return _rebuild(
        plan,
        steps=steps,
        parameters=parameters,
        history=(*plan.history, revision),
        version=plan.version + 1,
    )


def _apply_parameter(plan: Plan, values: dict[str, float], op: ParameterEdit) -> str:
    if op.parameter not in plan.parameters:
        names = ", ".join(plan.parameters)
        raise EditError(
            f"This plan has no parameter {op.parameter!r}; it has: {names}. The plan is unchanged."
        )
    p: Parameter = plan.parameters[op.parameter]
    if op.dimension != p.unit:
        what = "a speed (m/s, cm/s or mm/s)" if p.unit == "m/s" else "a length (m, cm or mm)"
        raise EditError(
            f"{p.name} is {what}, not {op.value:g} {op.unit}; give it in its own unit. The "
            "plan is unchanged."
        )
    old = values[op.parameter]
    if op.op == "set":
        new = op.metres
    elif op.op == "increase":
        new = old + op.metres
    else:
        new = old - op.metres
    if op.op != "set" and op.metres == 0:
        raise EditError(f"An {op.op} of {op.parameter} by 0 changes nothing; give an amount.")
    new = round(new, 9)
    if not p.min <= new <= p.max:
        u = p.unit
        raise EditError(
            f"{p.name} must be between {p.min:g} {u} and {p.max:g} {u} "
            f"({format_quantity(p.min, u)} to {format_quantity(p.max, u)}); the edit asks for "
            f"{new:.4g} {u} ({format_quantity(new, u)}). The plan is unchanged."
        )
    values[op.parameter] = new
    return f"{p.name}: {old:g} {p.unit} -> {new:g} {p.unit}"


def _reset(plan: Plan, values: dict[str, float], step: int | None) -> str:
    if step is None:
        names = list(plan.parameters)
    else:
        names = list(plan.steps[step - 1].parameters)
        if not names:
            raise EditError(
                f"Step {step} ({plan.steps[step - 1].primitive.value}) uses no parameters; "
                "nothing to reset. The plan is unchanged."
            )
    for name in names:
        values[name] = plan.parameters[name].default
    where = "all parameters" if step is None else f"parameters of step {step}"
    return f"reset {where} to defaults ({', '.join(names)})"


# ========================================================================= helpers
def _check_choice(command: str, spec: TaskSpec, reading: Reading) -> None:
    """A model chooses only among the plans that keep what the rules understood."""
    if reading.admits(spec):
        return
    named = [*reading.colors, *sorted(reading.kinds)]
    if reading.count is not None:
        named.append(str(reading.count))
    raise PlanningError(
        f"The language model read {command!r} as a {spec.category.value} task on "
        f"{', '.join(spec.objects)}"
        + (f" and the {spec.destination}" if spec.destination else "")
        + f", which does not keep what the rules understood of it ({', '.join(named)}); "
        "no plan was made. Rephrase the command."
    )


def _check_plan(plan: object) -> None:
    if not isinstance(plan, Plan):
        raise InvalidInputError(
            f"Expected a Plan from Planner.plan or Planner.edit, not {type(plan).__name__}."
        )
    if not plan.is_intact():
        raise EditError(
            "The plan's content no longer matches its digest (it was altered in place); "
            "make a new plan with Planner.plan."
        )


def _spec_of(plan: Plan) -> TaskSpec:
    return TaskSpec(
        category=plan.category,
        color=plan.color,
        count=plan.count,
        objects=plan.objects,
        destination=plan.destination,
    )


def _rebuild(plan: Plan, **changes: Any) -> Plan:
    """A new, validated plan with ``changes`` and a freshly computed digest."""
    data = {name: getattr(plan, name) for name in Plan.model_fields}
    data.update(changes)
    data["digest"] = ""
    return Plan(**data)


def _with_calls(plan: Plan, calls: list[dict[str, Any]]) -> Plan:
    meta = dict(plan.metadata)
    meta["llm_calls"] = [*meta.get("llm_calls", []), *calls]
    return _rebuild(plan, metadata=meta)


def _call_record(call: object, purpose: str) -> dict[str, Any]:
    """A language-model call record as plain JSON-able data."""
    if hasattr(call, "model_dump"):
        data = dict(call.model_dump(mode="json"))
    elif dataclasses.is_dataclass(call) and not isinstance(call, type):
        data = dataclasses.asdict(call)
    elif isinstance(call, Mapping):
        data = dict(call)
    else:
        raise InvalidInputError(
            f"The interpreter returned a call record of type {type(call).__name__}; expected "
            "a pydantic model, dataclass or mapping with model, prompt_tokens, "
            "completion_tokens and latency_s."
        )
    data["purpose"] = purpose
    return data


def _acceptable_wording(step: Step, text: object) -> bool:
    if isinstance(text, str):
        text = text.strip()  # stored stripped, as requests and commands are
    return wording_problem(text, step.parameters) is None  # the rule derive() holds it to
