"""The one list of tasks on the planning side: built-in modules, then entry-point plug-ins.

Found once, lazily, on the first question asked of the registry: every module of
``hammr.tasks`` but ``base``, ``registry``, ``shared`` and those starting with ``_`` is a
built-in task module that registers its task on import; then every entry point of the group
:data:`ENTRY_POINT_GROUP` installed by other packages is loaded (an entry point may name a
:class:`PlanningTask` instance, a subclass, or a module that calls :func:`register` itself).
Tasks are listed in the order of their ``order`` attribute, then of registration.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import pkgutil
import re
import threading
from collections.abc import Callable, Iterator, Mapping
from types import ModuleType
from typing import Generic, TypeVar

from hammr.errors import InvalidInputError
from hammr.plan import Category
from hammr.tasks.base import PlanningTask, check_declared

__all__ = [
    "ENTRY_POINT_GROUP",
    "Derived",
    "all_tasks",
    "generation",
    "get",
    "of_kind",
    "register",
    "unregister",
]

ENTRY_POINT_GROUP = "hammr.tasks"
"""The entry-point group other packages add tasks under
(``[project.entry-points."hammr.tasks"]`` in their pyproject.toml)."""

_NOT_TASKS = frozenset({"base", "registry", "shared"})
_NAME = re.compile(r"^[a-z][a-z0-9_]{0,63}$")

_lock = threading.RLock()
_tasks: dict[str, PlanningTask] = {}
_loaded = False
_failure: InvalidInputError | None = None
_generation = 0


def register(task: PlanningTask) -> PlanningTask:
    """Add ``task`` to the registry and return it.

    Raises:
        InvalidInputError: ``task`` is not a :class:`PlanningTask` instance, its name or kind
            is malformed, another task has its name, or it gives an edit alias or a noun a
            registered task already uses for something else, or it neither declares nor
            overrides how it is described or what perception is asked to find.
    """
    if not isinstance(task, PlanningTask):
        raise InvalidInputError(
            f"register() takes a PlanningTask instance, not {type(task).__name__}; subclass "
            "hammr.tasks.PlanningTask and register an instance of it."
        )
    name = getattr(task, "name", None)
    if not isinstance(name, str) or not _NAME.match(name):
        raise InvalidInputError(f"A task's name must be snake_case, 1-64 characters, not {name!r}.")
    kind = getattr(task, "category", None)
    if not isinstance(kind, Category) or not _NAME.match(kind.value):
        raise InvalidInputError(
            f"Task {name}'s category must be a snake_case hammr.plan.Category, e.g. "
            f"Category('slide'), not {kind!r}."
        )
    check_declared(task)
    with _lock:
        if name in _tasks:
            raise InvalidInputError(
                f"A task named {name!r} is registered already; give yours another name."
            )
        same = [t.name for t in _tasks.values() if t.category == kind]
        if same:
            raise InvalidInputError(
                f"Task {same[0]} is of kind {kind.value!r} already; give task {name} a "
                "category of its own."
            )
        _check_words(task)
        _tasks[name] = task
        _bump()
    return task


def unregister(name: str) -> None:
    """Remove the task called ``name`` (for tests, and for a plug-in being reloaded).

    Raises:
        InvalidInputError: no such task.
    """
    with _lock:
        _ensure_loaded()
        if name not in _tasks:
            raise InvalidInputError(f"No task named {name!r} is registered.")
        del _tasks[name]
        _bump()


def get(name: str) -> PlanningTask:
    """The registered task called ``name``.

    Raises:
        InvalidInputError: no such task (the message lists the registered ones).
    """
    with _lock:
        _ensure_loaded()
        task = _tasks.get(name) if isinstance(name, str) else None
        if task is None:
            names = ", ".join(t.name for t in all_tasks())
            raise InvalidInputError(f"Unknown task {name!r}; the registered tasks are: {names}.")
        return task


def of_kind(kind: object) -> PlanningTask:
    """The registered task of kind ``kind`` (one task a kind).

    Raises:
        InvalidInputError: no registered task is of that kind.
    """
    with _lock:
        for task in all_tasks():
            if task.category == kind:
                return task
        kinds = ", ".join(t.category.value for t in all_tasks())
        raise InvalidInputError(f"No registered task is of kind {kind!r}; the kinds are: {kinds}.")


def all_tasks() -> tuple[PlanningTask, ...]:
    """Every registered task, in order (``order``, then registration)."""
    with _lock:
        _ensure_loaded()
        ranked = sorted(enumerate(_tasks.values()), key=lambda it: (it[1].order, it[0]))
        return tuple(task for _, task in ranked)


def generation() -> int:
    """A number that changes whenever the set of tasks does (for caches of derived tables)."""
    with _lock:
        _ensure_loaded()
        return _generation


def _bump() -> None:
    global _generation
    _generation += 1


def _ensure_loaded() -> None:
    """Load the built-in modules and the entry points once; a plug-in that failed to load
    is the same typed error at every later question, never skipped."""
    global _loaded, _failure
    if _failure is not None:
        raise _failure
    if _loaded:
        return
    _loaded = True  # before importing: the modules call register() as they load
    package = importlib.import_module("hammr.tasks")
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name in _NOT_TASKS or info.name.startswith("_"):
            continue
        importlib.import_module(f"hammr.tasks.{info.name}")
    try:
        for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            _load_entry_point(entry)
    except InvalidInputError as exc:
        _failure = exc
        raise


def _load_entry_point(entry: importlib.metadata.EntryPoint) -> None:
    where = f"the task plug-in {entry.name!r} ({entry.value}, entry point {ENTRY_POINT_GROUP})"
    try:
        found = entry.load()
    except Exception as exc:
        raise InvalidInputError(
            f"Could not load {where}: {type(exc).__name__}: {exc}. Fix or uninstall it."
        ) from None
    if isinstance(found, type) and issubclass(found, PlanningTask):
        found = found()
    if isinstance(found, PlanningTask):
        if _tasks.get(found.name) is not found:
            register(found)
    elif not isinstance(found, ModuleType):
        raise InvalidInputError(
            f"{where} names a {type(found).__name__}; it must name a PlanningTask, a subclass "
            "of it, or a module that calls hammr.tasks.register()."
        )


def _check_words(task: PlanningTask) -> None:
    """Refuse a task whose edit aliases or nouns mean something else already."""
    from hammr.language.vocabulary import BASE_NOUNS

    aliases: dict[str, str] = {}
    nouns: dict[str, str] = dict(BASE_NOUNS)
    for other in _tasks.values():
        aliases.update({a: p.name for p in other.parameters for a in p.aliases})
        nouns.update(other.nouns)
    for parameter in task.parameters:
        for alias in parameter.aliases:
            if aliases.get(alias, parameter.name) != parameter.name:
                raise InvalidInputError(
                    f"Task {task.name}'s parameter {parameter.name} takes the edit alias "
                    f"{alias!r}, which already names {aliases[alias]}; choose another."
                )
    for word, kind in task.nouns.items():
        if nouns.get(word, kind) != kind:
            raise InvalidInputError(
                f"Task {task.name} reads {word!r} as a {kind}, but it already names a "
                f"{nouns[word]}; choose another word."
            )


K = TypeVar("K")
V = TypeVar("V")


class Derived(Mapping[K, V], Generic[K, V]):
    """A read-only table derived from the registered tasks by ``build``, rebuilt whenever the
    set of tasks changes (the verb table, the reference figures)."""

    def __init__(self, build: Callable[[], dict[K, V]]) -> None:
        self._build = build
        self._table: dict[K, V] = {}
        self._generation = -1

    def _current(self) -> dict[K, V]:
        now = generation()
        if now != self._generation:
            self._table, self._generation = self._build(), now
        return self._table

    def __getitem__(self, key: K) -> V:
        return self._current()[key]

    def __iter__(self) -> Iterator[K]:
        return iter(self._current())

    def __len__(self) -> int:
        return len(self._current())
