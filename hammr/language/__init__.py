"""Words -> task spec and edit operations, by rules.

Rooms: :mod:`~hammr.language.commands` (commands -> :class:`TaskSpec`: the one task the words
describe), :mod:`~hammr.language.reading` (each word's role, the object phrases),
:mod:`~hammr.language.accounting` (every word used or the part refused by name),
:mod:`~hammr.language.spec` (the spec and its one validation),
:mod:`~hammr.language.edits` (edit requests -> :data:`EditOp` values),
:mod:`~hammr.language.vocabulary` (the words the rules know) and
:mod:`~hammr.language.readers` (who read the words: the rules or a named model). Colour
words are :mod:`hammr.colors`. Every public name is re-exported here.
"""

from __future__ import annotations

from hammr.language.commands import parse_command
from hammr.language.edits import (
    EditNotUnderstood,
    EditOp,
    ParameterEdit,
    StepEdit,
    known_parameter_aliases,
    parse_edits,
)
from hammr.language.readers import (
    MAX_MODEL_NAME,
    RULES,
    is_model_name,
    is_reader,
    model_reader,
    names_a_model,
)
from hammr.language.spec import CommandNotUnderstood, Reading, TaskSpec, canonical_spec
from hammr.language.vocabulary import MAX_COMMAND_LENGTH, STACK_COUNTS

__all__ = [
    "MAX_COMMAND_LENGTH",
    "MAX_MODEL_NAME",
    "RULES",
    "STACK_COUNTS",
    "CommandNotUnderstood",
    "EditNotUnderstood",
    "EditOp",
    "ParameterEdit",
    "Reading",
    "StepEdit",
    "TaskSpec",
    "canonical_spec",
    "is_model_name",
    "is_reader",
    "known_parameter_aliases",
    "model_reader",
    "names_a_model",
    "parse_command",
    "parse_edits",
]
