"""The parser's machinery a task's reading uses: finding object phrases, colours and verbs.

A task's :meth:`~hammr.tasks.PlanningTask.read` builds its spec from a command's tagged words
(:class:`~hammr.language.reading._Words`) with these; each refusal ends with what hammr
supports (:func:`~hammr.language.vocabulary.supported`).
"""

from __future__ import annotations

from collections.abc import Sequence

from hammr.colors import COLOR_NAMES
from hammr.errors import PlanningError
from hammr.language.reading import _in_mentions, _Mention, _reading, _verbs_of, _Words
from hammr.language.spec import (
    CommandNotUnderstood,
    TaskSpec,
    object_phrase,
    perceived_destination,
)
from hammr.language.vocabulary import (
    CARRY_VERBS,
    GRASP_VERBS,
    GRASPABLE,
    LIFT_VERBS,
    PLACING,
    PUT_VERBS,
    STACK_COUNTS,
    STACK_VERBS,
    VERBS,
    supported,
)
from hammr.plan import Category

__all__ = [
    "CARRY_VERBS",
    "COLOR_NAMES",
    "GRASPABLE",
    "GRASP_VERBS",
    "LIFT_VERBS",
    "PLACING",
    "PUT_VERBS",
    "STACK_COUNTS",
    "STACK_VERBS",
    "VERBS",
    "CommandNotUnderstood",
    "PlanningError",
    "TaskSpec",
    "_Mention",
    "_Words",
    "_colour_of",
    "_grasping",
    "_has_verb",
    "_in_mentions",
    "_no_count",
    "_no_verb",
    "_of_kind",
    "_one_object",
    "_placing",
    "_reading",
    "_several_colours",
    "_span",
    "_verbs_of",
    "object_phrase",
    "perceived_destination",
    "stacking",
    "supported",
]

C = Category


def _has_verb(w: _Words, category: Category) -> bool:
    return any(category.value in VERBS.get(w.toks[i], ()) for i in _verbs_of(w))


def _placing(w: _Words) -> bool:
    """Whether an action word puts something somewhere (put, place, set, move, ...)."""
    return bool({w.toks[i] for i in _verbs_of(w)} & PLACING)


def _grasping(w: _Words) -> bool:
    """Whether an action word asks for a grasp (pick up, lift, hold; not get / move)."""
    return any(
        C.PICK_AND_LIFT.value in VERBS[w.toks[i]] and C.REACH.value not in VERBS[w.toks[i]]
        for i in _verbs_of(w)
    )


def _no_verb(w: _Words, noun: str) -> CommandNotUnderstood:
    return CommandNotUnderstood(
        f"Could not tell what to do with the {noun} in {w.text!r}: no action word hammr "
        f"knows. {supported()}",
        _reading(w),
    )


def _colour_of(w: _Words, m: _Mention, noun: str) -> str:
    colours = list(dict.fromkeys(m.colors))
    if len(colours) > 1:
        raise PlanningError(
            f"The command {w.text!r} names several colours ({', '.join(colours)}); name only "
            f"the colour of the object to act on. {supported()}"
        )
    if not colours:
        raise PlanningError(
            f"The command {w.text!r} does not say which {noun}: the scene holds several, so "
            f"name its colour, one of: {', '.join(COLOR_NAMES)}."
        )
    return colours[0]


def _of_kind(w: _Words, kinds: set[str]) -> list[_Mention]:
    return [m for m in w.mentions if m.kind in kinds]


def _span(m: _Mention) -> set[int]:
    return set(range(m.start, m.end))


def _several_colours(w: _Words, colours: Sequence[str]) -> PlanningError:
    return PlanningError(
        f"The command {w.text!r} names several colours ({', '.join(colours)}); name only the "
        f"colour of the object to act on. {supported()}"
    )


def _no_count(w: _Words) -> None:
    for m in w.mentions:
        if m.count is not None:
            raise PlanningError(
                f"Numbers are only read as the block count of a stack ({w.text!r}); to change "
                "heights or depths, edit the plan after it is made. " + supported()
            )
    if "number" in w.roles:
        raise PlanningError(
            f"Numbers are only read as the block count of a stack ({w.text!r}); to change "
            "heights or depths, edit the plan after it is made. " + supported()
        )


def _one_object(w: _Words) -> None:
    if "quantifier" in w.roles:
        raise PlanningError(f"Act on one object per command ({w.text!r}). {supported()}")


def stacking(w: _Words) -> bool:
    """Whether the command speaks of a stack: a stacking verb, a tower or pile, "each other"."""
    verbs = {w.toks[i] for i in _verbs_of(w)}
    return (
        bool(verbs & {"stack", "pile", "heap", "build", "arrange"})
        or any(m.kind == "structure" for m in w.mentions)
        or "each other" in " ".join(w.toks)
    )
