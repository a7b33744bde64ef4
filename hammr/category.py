"""The kind of a task (:class:`Category`): an open set of names, one per registered task.

A plan and a task spec hold their task's kind as plain text in JSON (``"category": "stack"``).
Kinds are interned: equal kinds are one object, also after a copy or a pickle round trip, so
``==`` and ``is`` agree; compare with ``==``. A kind is valid in a plan or a spec only when a
registered task (:mod:`hammr.tasks`) has it.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, ClassVar

from pydantic import GetCoreSchemaHandler
from pydantic_core import core_schema

from hammr.errors import InvalidInputError

__all__ = ["Category"]


class _CategoryType(type):
    """Iterating ``Category`` gives the kinds of the registered tasks, in registry order."""

    def __iter__(cls) -> Iterator[Category]:
        from hammr.tasks import registry

        return iter([task.category for task in registry.all_tasks()])


class Category(str, metaclass=_CategoryType):
    """What kind of manipulation a command asks for: a registered task's kind, an open set.

    A kind is the string a plan's JSON holds (``"reach"``); compare kinds with ``==``. The
    constants below are the built-in tasks' kinds. :data:`PRESS` (``"push"``: the value plans
    have always held) presses a button; :data:`PUSH` is its older name, kept for code that uses
    it. A kind is valid in a plan or a task spec only when a registered task has it
    (:func:`hammr.tasks.register`).
    """

    __slots__ = ()
    _interned: ClassVar[dict[str, Category]] = {}

    def __new__(cls, value: str) -> Category:
        """The one kind object of ``value`` (interned: equal kinds are the same object, also
        after a copy or a pickle round trip)."""
        if not isinstance(value, str):
            raise InvalidInputError(f"A task kind is text, not {type(value).__name__}.")
        text = str.__str__(value)
        kind = cls._interned.get(text)
        if kind is None:
            kind = cls._interned.setdefault(text, super().__new__(cls, text))
        return kind

    REACH: ClassVar[Category]
    PRESS: ClassVar[Category]
    PUSH: ClassVar[Category]
    PICK_AND_LIFT: ClassVar[Category]
    PICK_AND_PLACE: ClassVar[Category]
    STACK: ClassVar[Category]
    PLACE_ON: ClassVar[Category]
    """Put one object on another perceived object ("put the red block on the green block")."""

    @property
    def value(self) -> str:
        """The kind as plain text, as a plan's JSON holds it (``"reach"``)."""
        return str.__str__(self)

    def __repr__(self) -> str:
        return f"Category({self.value!r})"

    @classmethod
    def of(cls, value: object) -> Category:
        """The registered kind ``value`` names.

        Raises:
            InvalidInputError: no registered task has that kind (the message lists them).
        """
        from hammr.tasks import registry

        return registry.of_kind(value).category

    @classmethod
    def __get_pydantic_core_schema__(cls, source: Any, handler: GetCoreSchemaHandler) -> Any:
        return core_schema.no_info_after_validator_function(
            _registered_kind,
            core_schema.str_schema(),
            serialization=core_schema.plain_serializer_function_ser_schema(str.__str__),
        )


def _registered_kind(value: str) -> Category:
    try:
        return Category.of(value)
    except InvalidInputError as exc:
        raise ValueError(str(exc)) from None


Category.REACH = Category("reach")
Category.PRESS = Category.PUSH = Category("push")
Category.PICK_AND_LIFT = Category("pick_and_lift")
Category.PICK_AND_PLACE = Category("pick_and_place")
Category.STACK = Category("stack")
Category.PLACE_ON = Category("place_on")
