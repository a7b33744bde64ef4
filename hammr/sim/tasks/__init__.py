"""The simulated tasks (RLBench's five and placing one block on another) and their registry.

``TASKS`` maps each canonical name to its task; :func:`get_task` also accepts RLBench's class
names (``"PickAndLift"``) as aliases.
"""

from __future__ import annotations

from hammr.errors import InvalidInputError
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.pick_and_lift import PickAndLift
from hammr.sim.tasks.place_on import PlaceOn
from hammr.sim.tasks.push_button import PushButton
from hammr.sim.tasks.push_to_target import PushToTarget
from hammr.sim.tasks.put_rubbish_in_bin import PutRubbishInBin
from hammr.sim.tasks.reach_target import ReachTarget
from hammr.sim.tasks.stack_blocks import StackBlocks

__all__ = [
    "TASKS",
    "Layout",
    "PickAndLift",
    "PlaceOn",
    "PushButton",
    "PutRubbishInBin",
    "ReachTarget",
    "SceneObject",
    "StackBlocks",
    "Task",
    "World",
    "get_task",
    "task_names",
]

TASKS: dict[str, Task] = {
    task.name: task
    for task in (
        ReachTarget(),
        PushButton(),
        PickAndLift(),
        PutRubbishInBin(),
        StackBlocks(),
        PlaceOn(),
        PushToTarget(),
    )
}
"""Canonical name -> task: the paper's table in its order, then placing one block on another."""

_ALIASES: dict[str, str] = {
    alias: task.name for task in TASKS.values() for alias in (task.name, *task.aliases)
}


def task_names() -> tuple[str, ...]:
    """The canonical task names, in registry order."""
    return tuple(TASKS)


def get_task(name: str) -> Task:
    """The task called ``name``: a canonical name or an RLBench class name (``"PickAndLift"``).

    Raises:
        InvalidInputError: for any other name (the message lists the valid ones).
    """
    canonical = _ALIASES.get(name) if isinstance(name, str) else None
    if canonical is None:
        valid = ", ".join(f"{t.name} ({'/'.join(t.aliases)})" for t in TASKS.values())
        raise InvalidInputError(f"Unknown task {name!r}; valid tasks are: {valid}.")
    return TASKS[canonical]
