"""The simulator's task registry: each simulated task once, by name, open to other packages.

A task joins the registry by :meth:`TaskRegistry.register` (hammr's own tasks call it at the
end of their modules), or from another package through the entry-point group
:data:`ENTRY_POINT_GROUP`: each entry point is named after its task and points at a
:class:`~hammr.sim.tasks.base.Task` subclass (made with no arguments) or instance, e.g. in that
package's ``pyproject.toml``::

    [project.entry-points."hammr.sim_tasks"]
    slide_block = "my_cell.sim_tasks:SlideBlock"

Entry points are read lazily, once, at the first lookup (a failed read is raised again at every
lookup, never skipped). A simulated task shares only its name with its planning twin.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterator, Mapping
from importlib import metadata
from typing import TypeVar

from hammr.errors import InvalidInputError
from hammr.sim.tasks.base import Task

__all__ = ["ENTRY_POINT_GROUP", "TaskRegistry"]

ENTRY_POINT_GROUP = "hammr.sim_tasks"
"""The entry-point group other packages declare simulated tasks in."""

_NAME = re.compile(r"[a-z][a-z0-9_]*")
"""A canonical task name: snake_case, e.g. ``"pick_and_lift"``."""

T = TypeVar("T", bound="Task | type[Task]")


class TaskRegistry(Mapping[str, Task]):
    """Canonical task name -> task, in the order of registration; aliases resolve by
    :meth:`lookup`.

    Args:
        group: the entry-point group to discover tasks from at the first lookup; ``None``
            discovers nothing (a registry of one's own, e.g. in a test).
    """

    def __init__(self, group: str | None = ENTRY_POINT_GROUP) -> None:
        self._tasks: dict[str, Task] = {}
        self._aliases: dict[str, str] = {}
        self._group = group
        self._discovered = group is None
        self._discovering = False
        self._lock = threading.RLock()

    def register(self, task: T) -> T:
        """Add ``task`` (a :class:`Task` instance, or a subclass, made with no arguments) under
        its ``name`` and ``aliases``; returns its argument, so it may decorate a class.

        Registering a second instance of a class already registered under the same name
        changes nothing (a module imported again, or both imported and named by an entry
        point).

        Raises:
            InvalidInputError: not a task, a name that is not snake_case, no variations, or a
                name or alias another task already holds (the message names it).
        """
        if isinstance(task, type) and issubclass(task, Task):
            try:
                instance: object = task()
            except TypeError as exc:
                raise InvalidInputError(
                    f"register() makes a Task subclass with no arguments; {task.__name__} "
                    f"needs some ({exc}): register an instance instead."
                ) from exc
        else:
            instance = task
        if not isinstance(instance, Task):
            raise InvalidInputError(
                f"register() takes a hammr.sim.tasks.Task subclass or instance, got {task!r}."
            )
        name = getattr(instance, "name", None)
        if not isinstance(name, str) or not _NAME.fullmatch(name):
            raise InvalidInputError(
                f"A task's name must be snake_case (e.g. 'push_to_target'), got {name!r} from "
                f"{type(instance).__name__}; set the class attribute name."
            )
        count = getattr(instance, "num_variations", None)
        if not isinstance(count, int) or isinstance(count, bool) or count < 1:
            raise InvalidInputError(
                f"Task {name!r} must have num_variations of at least 1, got {count!r}."
            )
        aliases = tuple(instance.aliases)
        for key in aliases:
            if not isinstance(key, str) or not key:
                raise InvalidInputError(f"Task {name!r} has an alias that is no name: {key!r}.")
        with self._lock:
            existing = self._tasks.get(name)
            if existing is not None and type(existing) is type(instance):
                return task
            for key in (name, *aliases):
                holder = self._aliases.get(key)
                if holder is not None:
                    raise InvalidInputError(
                        f"Cannot register {type(instance).__name__} as {name!r}: the name "
                        f"{key!r} is taken by {type(self._tasks[holder]).__name__} ({holder}); "
                        "give the task another name."
                    )
            self._tasks[name] = instance
            for key in (name, *aliases):
                self._aliases[key] = name
        return task

    def lookup(self, name: str) -> Task:
        """The task called ``name``: a canonical name or an alias (``"PickAndLift"``).

        Raises:
            InvalidInputError: for any other name (the message lists the valid ones), or an
                entry point that does not load.
        """
        self._discover()
        canonical = self._aliases.get(name) if isinstance(name, str) else None
        if canonical is None:
            valid = ", ".join(
                f"{t.name} ({'/'.join(t.aliases)})" if t.aliases else t.name
                for t in self._tasks.values()
            )
            raise InvalidInputError(f"Unknown task {name!r}; valid tasks are: {valid}.")
        return self._tasks[canonical]

    def names(self) -> tuple[str, ...]:
        """The canonical task names, in registration order."""
        self._discover()
        return tuple(self._tasks)

    def __getitem__(self, name: str) -> Task:
        self._discover()
        return self._tasks[name]

    def __iter__(self) -> Iterator[str]:
        self._discover()
        return iter(tuple(self._tasks))

    def __len__(self) -> int:
        self._discover()
        return len(self._tasks)

    def _discover(self) -> None:
        """Register the tasks the installed packages declare in the entry-point group, once.

        Another thread's first lookup waits for it; a lookup from inside a plugin's own import
        (the same thread) sees the tasks registered so far."""
        if self._discovered or self._group is None:
            return
        with self._lock:
            if self._discovered or self._discovering:
                return
            self._discovering = True
            try:
                for point in metadata.entry_points(group=self._group):
                    self._load(point)
                self._discovered = True
            finally:
                self._discovering = False

    def _load(self, point: metadata.EntryPoint) -> None:
        where = f"entry point {point.name!r} = {point.value!r} in group {self._group!r}"
        if point.dist is not None:
            where += f" (package {point.dist.name})"
        try:
            loaded = point.load()
            task = loaded() if isinstance(loaded, type) and issubclass(loaded, Task) else loaded
        except Exception as exc:  # a plugin's own fault, named to the user
            raise InvalidInputError(
                f"The simulated task {where} does not load: {type(exc).__name__}: {exc}. Fix "
                "or uninstall that package."
            ) from exc
        if not isinstance(task, Task):
            raise InvalidInputError(
                f"The simulated task {where} is {loaded!r}, not a hammr.sim.tasks.Task subclass "
                "or instance. Fix or uninstall that package."
            )
        if task.name != point.name:
            raise InvalidInputError(
                f"The simulated task {where} is named {task.name!r}: name the entry point after "
                "its task."
            )
        self.register(task)
