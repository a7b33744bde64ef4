"""Who read a command or an edit request: the rules (``"rules"``) or a named model.

A plan says, for its command (``metadata["interpreted_by"]``, the "Read by" line an approver
is shown) and for each edit (:attr:`hammr.plan.Revision.interpreted_by`), who read the words.
When a language model read them it is named ``"llm:<model>"``, where ``<model>`` is a model
name as litellm spells one (``openai/gpt-5-mini``, ``ollama/qwen2.5:7b``,
``bedrock/anthropic.claude-3-sonnet-20240229-v1:0``): one token of letters, digits and
``. _ - / : @``, starting with a letter or digit, at most :data:`MAX_MODEL_NAME` characters.
Nothing else stands as a reader: a plan read from JSON cannot put sentences of its own on the
approver's screen under the name of a model.
"""

from __future__ import annotations

import re

from hammr.errors import HammrError

__all__ = [
    "MAX_MODEL_NAME",
    "RULES",
    "is_model_name",
    "is_reader",
    "model_reader",
    "names_a_model",
]

RULES = "rules"
"""The reader of words hammr's own edit and command rules read."""

MAX_MODEL_NAME = 100
"""Longest model name accepted, characters."""

_MODEL_NAME = re.compile(rf"[A-Za-z0-9][A-Za-z0-9._/:@-]{{0,{MAX_MODEL_NAME - 1}}}")
_PREFIX = "llm:"


def is_model_name(name: object) -> bool:
    """Whether ``name`` is a model name: one token of letters, digits and ``. _ - / : @``."""
    return type(name) is str and _MODEL_NAME.fullmatch(name) is not None


def names_a_model(reader: object) -> bool:
    """Whether ``reader`` is how hammr names a language model that read words:
    ``"llm:<model>"`` with ``<model>`` a model name (:func:`is_model_name`)."""
    return (
        type(reader) is str and reader.startswith(_PREFIX) and is_model_name(reader[len(_PREFIX) :])
    )


def is_reader(reader: object) -> bool:
    """Whether ``reader`` is ``"rules"`` or names a model (:func:`names_a_model`)."""
    return (reader == RULES and type(reader) is str) or names_a_model(reader)


def model_reader(model: object, error: type[HammrError]) -> str:
    """``"llm:<model>"`` for the model that read some words.

    Raises:
        error: ``model`` is not a model name (the interpreter named its model otherwise).
    """
    if not is_model_name(model):
        raise error(
            f"The language model's name {model!r} is not a model name (letters, digits and "
            f". _ - / : @, at most {MAX_MODEL_NAME} characters, as litellm names models); name "
            "the model that read the words so, e.g. 'openai/gpt-5-mini'."
        )
    return _PREFIX + str(model)
