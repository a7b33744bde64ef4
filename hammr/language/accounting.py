"""Every part of a command accounted for: what hammr cannot do, and what a task leaves over.

:func:`refuse_unsupported` refuses, quoting the clause, any word of a task hammr cannot do (a
rotation, a tool, a drawer, a direction, a spatial relation, a colour outside the 20, an object
chosen by size or position); :func:`account` checks, once a task is chosen, that the task used
every remaining word: a known word it does not use is refused by name, unknown words raise
:class:`~hammr.language.spec.CommandNotUnderstood` so that a language model may be asked.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hammr.colors import COLOR_NAMES
from hammr.errors import PlanningError
from hammr.language.reading import (
    _kind_at,
    _next_mention_kind,
    _not_understood,
    _Words,
)
from hammr.language.vocabulary import (
    DETERMINERS,
    UNSUPPORTED_ACTIONS,
    VERBS,
    supported,
)

if TYPE_CHECKING:
    from hammr.tasks.base import PlanningTask

__all__ = ["account", "refuse_unsupported"]


_SELF_TOOLS = {"use", "using", "with"}
"""Words of tool use that are fine when the tool is the robot's own gripper (or a button)."""


def refuse_unsupported(w: _Words) -> None:
    """Refuse, naming the part, anything hammr knows it cannot do."""
    for i, role in enumerate(w.roles):
        t = w.toks[i]
        if role == "unknown_colour":
            raise PlanningError(
                f"{t} is not a colour hammr knows ({w.text!r}); name one of: "
                f"{', '.join(COLOR_NAMES)}."
            )
        if role == "unsupported":
            if t in _SELF_TOOLS and _next_mention_kind(w, i) in {"self", "button"}:
                continue  # "use the gripper", "use the button to turn on the light"
            what = UNSUPPORTED_ACTIONS.get(t, "that")
            raise PlanningError(
                f"hammr cannot do '{w.clause(i)}' in {w.text!r} ({what} is not among its "
                f"tasks); it plans a command only when it can do every part of it. {supported()}"
            )
        kind = _kind_at(w, i) if role == "noun" else None
        if kind in {"tool", "unsupported", "tomato"}:
            reason = {
                "tool": "hammr uses no tools but its own gripper",
                "unsupported": f"hammr has no task with a {t}",
                "tomato": "the tomatoes stay where they are; only the rubbish goes in the bin",
            }[kind]
            raise PlanningError(
                f"Cannot plan '{w.clause(i)}' in {w.text!r}: {reason}. {supported()}"
            )
        if role in {"direction", "spatial"}:
            raise PlanningError(
                f"hammr cannot do '{w.clause(i)}' in {w.text!r}: its tasks take no direction "
                f"or placement beside other objects ('{t}'). {supported()}"
            )
        if role == "discriminating" and _next_mention_kind(w, i) != "structure":
            raise PlanningError(
                f"hammr tells objects apart by colour only, not by '{t}' ({w.text!r}); name the "
                f"object's colour, one of: {', '.join(COLOR_NAMES)}."
            )


_ALWAYS = {"determiner", "courtesy", "conj", "adjective", "pronoun"}


def account(w: _Words, task: PlanningTask, used: set[int]) -> None:
    """Refuse (naming it) any part of the command the chosen task does not use."""
    category = task.category
    left: list[int] = []
    for i, role in enumerate(w.roles):
        if i in used:
            continue
        t = w.toks[i]
        if role == "verb":
            if category.value in VERBS[t] or t == "make":
                continue  # "make the robot reach ...", "make a stack"
        elif role == "noun" or role == "color" or role == "number":
            kind = _kind_at(w, i)
            if role == "noun" and kind in task.loose_kinds:
                before = [x for x in w.toks[:i] if x not in DETERMINERS]
                loose = task.table_anywhere
                if kind != "table" or loose or (before and before[-1] in {"from", "off"}):
                    continue
        elif role == "particle":
            if t in task.particles:
                continue
        elif role in _ALWAYS | task.roles or (
            role in {"unsupported", "with", "of"} and t in _SELF_TOOLS
        ):
            continue
        if task.uses_word(w, i):
            continue
        left.append(i)
    if not left:
        return
    unknown = [i for i in left if w.roles[i] == "unknown"]
    if len(unknown) == len(left):
        words = ", ".join(repr(w.toks[i]) for i in unknown)
        raise _not_understood(w, f"the rules do not know {words}")
    first = next(i for i in left if w.roles[i] != "unknown")
    raise PlanningError(
        f"hammr cannot plan '{w.clause(first)}' in {w.text!r}: the rest reads as a "
        f"{category.value} task, which does not use '{w.toks[first]}', and hammr does not make "
        f"a plan that leaves part of a command out. {supported()}"
    )
