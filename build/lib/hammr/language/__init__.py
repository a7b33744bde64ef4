"""Words -> task spec and edit operations, by rules.

Rooms: :mod:`~hammr.language.commands` (commands -> :class:`TaskSpec`, every word
accounted for), :mod:`~hammr.language.spec` (the spec and its one validation),
:mod:`~hammr.language.edits` (edit requests -> :data:`EditOp` values) and
:mod:`~hammr.language.vocabulary` (the words the rules know). Colour words are
:mod:`hammr.colors`. Every public name is re-exported here.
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
from hammr.language.spec import CommandNotUnderstood, Reading, TaskSpec, canonical_spec
from hammr.language.vocabulary import MAX_COMMAND_LENGTH, STACK_COUNTS

__all__ = [
    "MAX_COMMAND_LENGTH",
    "STACK_COUNTS",
    "CommandNotUnderstood",
    "EditNotUnderstood",
    "EditOp",
    "ParameterEdit",
    "Reading",
    "StepEdit",
    "TaskSpec",
    "canonical_spec",
    "known_parameter_aliases",
    "parse_command",
    "parse_edits",
]
