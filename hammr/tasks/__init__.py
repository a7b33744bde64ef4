"""Tasks as modules: the planning side of every task, and the registry that lists them.

A task is one :class:`PlanningTask` subclass in one module, registered with :func:`register`;
the built-in ones are the modules of this package (``reach_target``, ``push_button``,
``pick_and_lift``, ``put_rubbish_in_bin``, ``stack_blocks``, ``place_on``), and other packages
add theirs through the entry-point group ``hammr.tasks`` (see docs/tasks.md, "Write a task").
:func:`get` and :func:`all` answer from the registry; it is read once, lazily.
"""

from __future__ import annotations

from hammr.tasks.base import (
    ParameterSpec,
    PlanningTask,
    ReferenceFigures,
    SequenceState,
    raw_step,
)
from hammr.tasks.registry import ENTRY_POINT_GROUP, get, register, unregister
from hammr.tasks.registry import all_tasks as all

__all__ = [
    "ENTRY_POINT_GROUP",
    "ParameterSpec",
    "PlanningTask",
    "ReferenceFigures",
    "SequenceState",
    "all",
    "get",
    "raw_step",
    "register",
    "unregister",
]
