"""Free text -> the same validated data the language rules produce, through any litellm model.

A model named by the user (any litellm model string: ``"openai/gpt-5-mini"``,
``"anthropic/claude-sonnet-4-5"``, ``"ollama/qwen2.5"``) may widen what hammr *understands*,
never what it may *do*: its replies fill only :class:`~hammr.language.TaskSpec`,
:data:`~hammr.language.EditOp` and the wording of step justifications, and every reply goes
through the same checks a rule-made result passes (:func:`hammr.language.canonical_spec`).
It never produces coordinates, steps, tool calls or risk levels, and it never sees the robot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

from hammr.errors import EditError, InvalidInputError, PlanningError
from hammr.language import (
    MAX_COMMAND_LENGTH,
    EditOp,
    ParameterEdit,
    StepEdit,
    TaskSpec,
    canonical_spec,
)
from hammr.language.readers import MAX_MODEL_NAME, is_model_name
from hammr.llm.prompts import (
    _command_messages,
    _edit_messages,
    _PlanContext,
    _wording_messages,
    categories_sentence,
)
from hammr.llm.schemas import (
    CommandReply,
    EditReply,
    ParameterEditReply,
    WordingReply,
    _Error,
    _first_problem,
    _ReplyT,
)
from hammr.llm.transport import (
    _RESERVED_OPTIONS,
    DEFAULT_NUM_RETRIES,
    DEFAULT_TIMEOUT_S,
    LLMCall,
    complete,
)
from hammr.plan import Category, Plan

__all__ = ["LLMInterpreter"]


class LLMInterpreter:
    """Turns free text into validated task specs and edits through one litellm model.

    Args:
        model: a litellm model string, e.g. ``"openai/gpt-5-mini"``, ``"anthropic/..."`` or
            ``"ollama/qwen2.5"`` (with ``api_base`` for a local server).
        options: keyword arguments for ``litellm.completion`` (``api_base``, ``api_key``,
            ``timeout`` in seconds, ``num_retries``, ``mock_response``, ``drop_params``, ...).
            ``timeout`` defaults to :data:`DEFAULT_TIMEOUT_S`, ``num_retries`` to
            :data:`DEFAULT_NUM_RETRIES`. hammr sets ``messages`` and ``response_format`` itself
            and allows no tools or streaming.
        retry_wait_s: first back-off between retries, seconds; doubles each retry, at most 8 s.

    Raises:
        InvalidInputError: the model string or an option is malformed.
    """

    def __init__(
        self,
        model: str,
        options: Mapping[str, Any] | None = None,
        *,
        retry_wait_s: float = 1.0,
    ) -> None:
        if not is_model_name(model):  # it names the reader the approver is shown
            raise InvalidInputError(
                f"The model must be a litellm model string such as 'openai/gpt-5-mini' or "
                f"'ollama/qwen2.5' (letters, digits and . _ - / : @, at most "
                f"{MAX_MODEL_NAME} characters), not {model!r}."
            )
        if options is None:
            options = {}
        if not isinstance(options, Mapping):
            raise InvalidInputError(
                f"llm_options must be a mapping of litellm.completion keyword arguments, "
                f"not {type(options).__name__}."
            )
        opts = dict(options)
        for key in opts:
            if not isinstance(key, str):
                raise InvalidInputError(f"llm_options keys must be strings, not {key!r}.")
        reserved = sorted(_RESERVED_OPTIONS.intersection(opts))
        if reserved:
            raise InvalidInputError(
                f"llm_options may not set {', '.join(reserved)}: hammr sets the messages and the "
                "JSON reply format itself, asks for one reply, and allows no tools or streaming "
                "(use num_retries for retries)."
            )
        timeout = opts.pop("timeout", DEFAULT_TIMEOUT_S)
        if (
            isinstance(timeout, bool)
            or not isinstance(timeout, int | float)
            or not math.isfinite(timeout)
            or timeout <= 0
        ):
            raise InvalidInputError(
                f"llm_options['timeout'] must be a positive number of seconds, not {timeout!r}."
            )
        num_retries = opts.pop("num_retries", DEFAULT_NUM_RETRIES)
        if isinstance(num_retries, bool) or not isinstance(num_retries, int) or num_retries < 0:
            raise InvalidInputError(
                f"llm_options['num_retries'] must be a whole number >= 0, not {num_retries!r}."
            )
        if (
            isinstance(retry_wait_s, bool)
            or not isinstance(retry_wait_s, int | float)
            or not math.isfinite(retry_wait_s)
            or retry_wait_s < 0
        ):
            raise InvalidInputError(
                f"retry_wait_s must be a number of seconds >= 0, not {retry_wait_s!r}."
            )
        self.model = model
        self.timeout_s = float(timeout)
        self.num_retries = num_retries
        self.retry_wait_s = float(retry_wait_s)
        self._options = opts

    def __repr__(self) -> str:
        return (
            f"LLMInterpreter(model={self.model!r}, timeout_s={self.timeout_s}, "
            f"num_retries={self.num_retries})"
        )

    # -- the three questions a model may answer ----------------------------------------------

    def interpret_command(self, command: str) -> tuple[TaskSpec, LLMCall]:
        """Map a command the rules could not classify to a task spec.

        The reply is validated here and put in canonical form by
        :func:`hammr.language.canonical_spec`, the same check a rule-made spec passes.

        Raises:
            PlanningError: the command is not one line of text of at most
                ``hammr.language.MAX_COMMAND_LENGTH`` characters; the call failed; the reply
                is invalid, names no supported task, or describes one hammr cannot plan.
        """
        text = _check_text(command, "command", PlanningError)
        reply, call = self._ask(_command_messages(text), CommandReply, PlanningError)
        if reply.category is None:
            raise PlanningError(
                f"The model {self.model!r} found no supported task in {text!r}: hammr can "
                f"{categories_sentence()}."
            )
        try:
            spec = canonical_spec(
                TaskSpec(
                    category=Category(reply.category),
                    color=reply.color,
                    count=reply.count,
                    objects=tuple(reply.objects),
                    destination=reply.destination,
                )
            )
        except (ValidationError, PlanningError) as exc:
            reason = _first_problem(exc) if isinstance(exc, ValidationError) else str(exc)
            raise PlanningError(
                f"The model {self.model!r} read {text!r} as a task hammr cannot plan: "
                f"{reason.rstrip('.')}."
            ) from None
        return spec, call

    def interpret_edit(self, text: str, plan: Plan) -> tuple[list[EditOp], LLMCall]:
        """Map a free-form edit ("go a bit lower when grabbing") to structured edits of ``plan``.

        The model sees the plan's parameter names, values, ranges and units and its step list;
        every edit it names must refer to one of these.

        Raises:
            InvalidInputError: ``plan`` is not a :class:`~hammr.plan.Plan`.
            EditError: ``text`` is not one line of text of at most
                ``hammr.language.MAX_COMMAND_LENGTH`` characters; the call failed; the reply
                is invalid, names an unknown parameter or step, or contains no edit.
        """
        request = _check_text(text, "edit request", EditError)
        context = _PlanContext.of(plan)
        reply, call = self._ask(_edit_messages(request, context), EditReply, EditError)
        if not reply.edits:
            raise EditError(
                f"The model {self.model!r} found no edit it could make from {request!r}: "
                f"name a parameter ({', '.join(context.parameter_names) or 'none'}) to set, "
                "increase or decrease, or a step to remove."
            )
        edits: list[EditOp] = []
        for item in reply.edits:
            try:
                if isinstance(item, ParameterEditReply):
                    if item.parameter not in context.parameter_names:
                        raise EditError(
                            f"The model {self.model!r} named the parameter {item.parameter!r}, "
                            "which this plan does not have: the parameters are "
                            f"{', '.join(context.parameter_names) or 'none'}."
                        )
                    edits.append(
                        ParameterEdit(
                            parameter=item.parameter, op=item.op, value=item.value, unit=item.unit
                        )
                    )
                else:
                    if item.step is not None and item.step not in context.step_numbers:
                        raise EditError(
                            f"The model {self.model!r} named step {item.step}, but "
                            f"{context.steps_sentence()}."
                        )
                    edits.append(StepEdit(op=item.op, step=item.step))
            except ValidationError as exc:
                raise EditError(
                    f"The model {self.model!r} proposed an edit hammr cannot make: "
                    f"{_first_problem(exc)}."
                ) from None
        return edits, call

    def word_justifications(self, plan: Plan) -> tuple[dict[int, str], LLMCall]:
        """Ask the model to reword the steps' justifications (text only, at most
        :data:`MAX_JUSTIFICATION_CHARS` characters each, no numbers).

        Returns:
            step index -> new wording, for the steps the model reworded.

        Raises:
            PlanningError: the call failed, or the reply is invalid or names an unknown or
                repeated step.
        """
        context = _PlanContext.of(plan)
        reply, call = self._ask(_wording_messages(context), WordingReply, PlanningError)
        wording: dict[int, str] = {}
        for item in reply.justifications:
            if item.step not in context.step_numbers:
                raise PlanningError(
                    f"The model {self.model!r} reworded step {item.step}, but "
                    f"{context.steps_sentence()}."
                )
            if item.step in wording:
                raise PlanningError(
                    f"The model {self.model!r} reworded step {item.step} twice; each step may "
                    "be reworded once."
                )
            wording[item.step] = item.text
        return wording, call

    # -- one validated call ------------------------------------------------------------------
    def _ask(
        self,
        messages: list[dict[str, str]],
        schema: type[_ReplyT],
        error: type[_Error],
    ) -> tuple[_ReplyT, LLMCall]:
        return complete(
            self.model,
            messages,
            schema,
            error,
            timeout_s=self.timeout_s,
            num_retries=self.num_retries,
            retry_wait_s=self.retry_wait_s,
            options=self._options,
        )


def _check_text(text: object, what: str, error: type[_Error]) -> str:
    """The stripped text, or ``error``: same limits as the rules (``hammr.language``)."""
    if not isinstance(text, str):
        raise error(f"The {what} must be text (str), not {type(text).__name__}.")
    stripped = text.strip()
    if not stripped:
        raise error(f"The {what} is empty: say in words what the robot should do.")
    if len(stripped) > MAX_COMMAND_LENGTH:
        raise error(
            f"The {what} is {len(stripped)} characters long; at most {MAX_COMMAND_LENGTH} are "
            "accepted."
        )
    if any(not ch.isprintable() for ch in stripped):
        raise error(f"The {what} contains control characters; give plain text on one line.")
    return stripped
