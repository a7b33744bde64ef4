"""Free text -> the same validated data the language rules produce, through any litellm model.

Rooms: :mod:`~hammr.llm.schemas` (what a model may say, strictly validated),
:mod:`~hammr.llm.transport` (the only code that imports litellm, lazily, with retries and
failure messages), :mod:`~hammr.llm.prompts` (what the model is told) and
:mod:`~hammr.llm.interpretation` (:class:`LLMInterpreter`, which puts them together).
``import hammr.llm`` loads neither litellm nor the network.

A model may widen what hammr *understands*, never what it may *do*: its replies fill only
task specs, edit operations and the wording of step justifications; every reply is validated
(strict JSON, no extra fields, known categories, colours and parameters only), and every
litellm failure becomes a :class:`~hammr.errors.PlanningError` or
:class:`~hammr.errors.EditError` with a sentence that says what to check.
"""

from __future__ import annotations

from hammr.llm.interpretation import LLMInterpreter
from hammr.llm.schemas import MAX_EDITS, MAX_JUSTIFICATION_CHARS
from hammr.llm.transport import DEFAULT_NUM_RETRIES, DEFAULT_TIMEOUT_S, LLMCall

__all__ = [
    "DEFAULT_NUM_RETRIES",
    "DEFAULT_TIMEOUT_S",
    "MAX_EDITS",
    "MAX_JUSTIFICATION_CHARS",
    "LLMCall",
    "LLMInterpreter",
]
