"""Calling a model through litellm: the only code in hammr that imports litellm (lazily).

:func:`complete` sends one request (``response_format`` = a reply schema), retries transient
failures itself (timeouts, lost connections, rate limits, server errors: ``num_retries``
further attempts after the first, exponential back-off), maps every litellm failure to the
caller's error type with a sentence that says what to check (API key, model name, server
address), and returns the validated reply with a record of what the call cost.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from hammr.llm.schemas import _Error, _parse_reply, _ReplyT

# litellm fetches a price list over the network at import unless told not to.
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")

__all__ = ["DEFAULT_NUM_RETRIES", "DEFAULT_TIMEOUT_S", "LLMCall", "complete"]

DEFAULT_TIMEOUT_S = 60.0
"""Seconds litellm waits for one reply before the attempt counts as timed out."""

DEFAULT_NUM_RETRIES = 2
"""Further attempts after the first, for transient failures only."""


_RESERVED_OPTIONS = frozenset(
    {
        "model",
        "messages",
        "response_format",
        "stream",
        "tools",
        "tool_choice",
        "functions",
        "function_call",
        "n",
        "max_retries",
    }
)
"""Options hammr sets itself (or forbids): a model must answer once, in JSON, with no tools."""


class LLMCall(BaseModel):
    """What one model call cost: recorded in ``plan.metadata`` and in the audit log.

    Attributes:
        model: the litellm model string the call used, as the user named it.
        prompt_tokens: input tokens the provider reported, or ``None`` where it reported none.
        completion_tokens: output tokens the provider reported, or ``None``.
        latency_s: wall-clock seconds from the first request to the validated reply, retries
            and back-off included.
        attempts: requests made (1 plus the retries that were needed).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    model: str = Field(min_length=1)
    prompt_tokens: int | None = Field(default=None, ge=0)
    completion_tokens: int | None = Field(default=None, ge=0)
    latency_s: float = Field(ge=0.0, allow_inf_nan=False)
    attempts: int = Field(default=1, ge=1)


def complete(
    model: str,
    messages: list[dict[str, str]],
    schema: type[_ReplyT],
    error: type[_Error],
    *,
    timeout_s: float,
    num_retries: int,
    retry_wait_s: float,
    options: Mapping[str, Any],
) -> tuple[_ReplyT, LLMCall]:
    """One validated model call: the reply as ``schema`` and what the call cost.

    Raises:
        error: the optional packages are missing, the call failed (after the retries a
            transient failure allows), or the reply is empty, a tool call, cut short, or
            invalid for ``schema``.
    """
    litellm = _import_litellm(error)
    start = time.perf_counter()
    attempts = 0

    def once() -> Any:
        nonlocal attempts
        attempts += 1
        return litellm.completion(
            model=model,
            messages=messages,
            response_format=schema,
            timeout=timeout_s,
            num_retries=0,
            **options,
        )

    try:
        response = _with_retries(once, num_retries, retry_wait_s, litellm)
    except Exception as exc:
        raise error(_describe_failure(exc, model, options, timeout_s, litellm)) from exc
    content = _reply_content(response, model, error)
    reply = _parse_reply(content, schema, model, error)
    usage = getattr(response, "usage", None)
    call = LLMCall(
        model=model,
        prompt_tokens=_token_count(usage, "prompt_tokens"),
        completion_tokens=_token_count(usage, "completion_tokens"),
        latency_s=time.perf_counter() - start,
        attempts=attempts,
    )
    return reply, call


# --- calling litellm ------------------------------------------------------------------------


def _import_litellm(error: type[_Error]) -> Any:
    try:
        import litellm
        import tenacity  # noqa: F401  (used by _with_retries; checked here for a clear error)
    except ImportError as exc:
        raise error(
            f"Planning with a language model needs the optional packages litellm and tenacity "
            f"({exc.name} is missing): install them with pip install 'hammr[llm]'."
        ) from None
    litellm.suppress_debug_info = True
    return litellm


_Failure = Literal[
    "credentials", "not_found", "timeout", "connection", "rate", "no_provider", "request", "server"
]


def _classify(exc: BaseException, litellm: Any) -> _Failure:
    """Sort a litellm failure by what the user should check (by type, then HTTP status)."""
    status = getattr(exc, "status_code", None)
    if (
        isinstance(exc, litellm.AuthenticationError | litellm.PermissionDeniedError)
        or status in (401, 403)
        or _mentions_credentials(exc)
    ):
        return "credentials"
    if isinstance(exc, litellm.NotFoundError) or status == 404:
        return "not_found"
    if isinstance(exc, litellm.Timeout) or status in (408, 504):
        return "timeout"
    if isinstance(exc, litellm.APIConnectionError):
        return "connection"
    if isinstance(exc, litellm.RateLimitError) or status == 429:
        return "rate"
    if isinstance(exc, litellm.BadRequestError) or (isinstance(status, int) and status < 500):
        if "provider not provided" in str(exc).lower():
            return "no_provider"
        return "request"
    return "server"


def _is_transient(exc: BaseException, litellm: Any) -> bool:
    """Whether another attempt may succeed: timeouts, lost connections, rate limits, 5xx."""
    return _classify(exc, litellm) in ("timeout", "connection", "rate", "server")


def _with_retries(once: Callable[[], Any], num_retries: int, wait_s: float, litellm: Any) -> Any:
    from tenacity import Retrying, retry_if_exception, stop_after_attempt, wait_exponential

    retrying = Retrying(
        stop=stop_after_attempt(num_retries + 1),
        wait=wait_exponential(multiplier=wait_s, max=8.0),
        retry=retry_if_exception(lambda exc: _is_transient(exc, litellm)),
        reraise=True,
    )
    return retrying(once)


def _mentions_credentials(exc: BaseException) -> bool:
    text = str(exc).lower()
    return "missing credentials" in text or "api_key" in text or "api key" in text


def _detail(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    first = lines[0] if lines else ""
    if len(first) > 200:
        first = first[:197] + "..."
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def _describe_failure(
    exc: BaseException, model: str, options: Mapping[str, Any], timeout_s: float, litellm: Any
) -> str:
    """A sentence that says what failed and what the user should check."""
    api_base = options.get("api_base") or options.get("base_url")
    where = f" at {api_base}" if api_base else ""
    detail = _detail(exc)
    kind = _classify(exc, litellm)
    if kind == "credentials":
        return (
            f"The provider of model {model!r}{where} rejected or lacks the credentials: check the "
            "API key (OPENAI_API_KEY, ANTHROPIC_API_KEY, ... in the environment, or api_key in "
            f"llm_options). ({detail})"
        )
    if kind == "not_found":
        return (
            f"The model {model!r} or its endpoint was not found{where}: check the model name "
            "(with its provider prefix, e.g. 'openai/gpt-5-mini' or 'ollama/qwen2.5') and the "
            f"server address (api_base). ({detail})"
        )
    if kind == "timeout":
        return (
            f"The model {model!r} did not answer within {timeout_s:g} s{where}: check that the "
            "server address is right and the server is running, or raise llm_options['timeout']. "
            f"({detail})"
        )
    if kind == "connection":
        return (
            f"Could not reach the server for model {model!r}{where}: check the server address "
            f"(api_base), that the server is running, and the network. ({detail})"
        )
    if kind == "rate":
        return (
            f"The provider of model {model!r} refused the request for rate or quota limits: wait "
            f"and try again, or check the account's quota and API key. ({detail})"
        )
    if kind == "no_provider":
        return (
            f"litellm cannot tell the provider from the model name {model!r}: check the model "
            "name and prefix it with its provider, e.g. 'openai/gpt-5-mini', "
            f"'anthropic/claude-sonnet-4-5' or 'ollama/qwen2.5'. ({detail})"
        )
    if kind == "request":
        return (
            f"The provider refused the request for model {model!r}{where}: check the model name, "
            "that the model supports JSON replies, and llm_options (drop_params=True drops "
            f"parameters a model does not accept). ({detail})"
        )
    return (
        f"Calling model {model!r}{where} failed: check the server address (api_base), the model "
        f"name and the API key. ({detail})"
    )


def _token_count(usage: Any, name: str) -> int | None:
    value = getattr(usage, name, None) if usage is not None else None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        return None
    return value


def _reply_content(response: Any, model: str, error: type[_Error]) -> str:
    try:
        choice = response.choices[0]
        message = choice.message
    except (AttributeError, IndexError, TypeError):
        raise error(
            f"The model {model!r} returned no reply: check the server address (api_base) points "
            "at an OpenAI-compatible chat-completions server."
        ) from None
    if getattr(message, "tool_calls", None) or getattr(message, "function_call", None):
        raise error(
            f"The model {model!r} answered with a tool call; hammr accepts only a JSON reply and "
            "gives models no tools."
        )
    if getattr(choice, "finish_reason", None) == "length":
        raise error(
            f"The model {model!r} stopped before finishing its reply (token limit): raise "
            "max_tokens in llm_options or use another model."
        )
    content = getattr(message, "content", None)
    if not isinstance(content, str) or not content.strip():
        raise error(f"The model {model!r} returned an empty reply; hammr needs a JSON object.")
    return content.strip()
