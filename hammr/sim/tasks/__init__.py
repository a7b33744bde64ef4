"""The simulated tasks and their registry (RLBench's five, placing one block on another, and any
a package of one's own adds).

A task is one module: its layout, variations, success check and scripted oracle in one
:class:`Task` subclass, which the module registers with :func:`register`. Other packages add
tasks the same way or through the entry-point group ``hammr.sim_tasks``
(:mod:`hammr.sim.tasks.registry`; docs/sim-tasks.md walks through one).

``TASKS`` maps each canonical name to its task, in registration order (hammr's own first, in
the paper's table order); :func:`get_task` also accepts aliases such as RLBench's class names
(``"PickAndLift"``).
"""

from __future__ import annotations

import importlib

from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.registry import ENTRY_POINT_GROUP, TaskRegistry

__all__ = [
    "ENTRY_POINT_GROUP",
    "TASKS",
    "Layout",
    "SceneObject",
    "Task",
    "TaskRegistry",
    "World",
    "get_task",
    "register",
    "task_names",
]

TASKS = TaskRegistry(ENTRY_POINT_GROUP)
"""Canonical name -> task: every simulated task, hammr's own and those other packages add."""

register = TASKS.register
"""Add a task to the simulator's registry (:meth:`TaskRegistry.register`)."""

get_task = TASKS.lookup
"""The task of a canonical name or alias (:meth:`TaskRegistry.lookup`)."""

task_names = TASKS.names
"""The canonical task names, in registration order (:meth:`TaskRegistry.names`)."""

_BUILT_IN = (
    "reach_target",
    "push_button",
    "pick_and_lift",
    "put_rubbish_in_bin",
    "stack_blocks",
    "place_on",
    "push_to_target",
)
"""hammr's own task modules, imported (each registers its task) in the paper's table order."""

for _module in _BUILT_IN:
    importlib.import_module(f"{__name__}.{_module}")
