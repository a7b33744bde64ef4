"""Commands in words -> a :class:`~hammr.language.spec.TaskSpec` by rules, every word used.

:func:`parse_command` reads the object phrases of a command (colour, noun, count), its action
words, prepositions and particles, decides the one task they describe, and then checks that
every word was used by that task. It never guesses and never drops a part:

- a part that names something hammr cannot do (a rotation, a tool, a drawer, a direction, a
  spatial relation, a colour outside the 20, an object chosen by size or position, a second
  destination) is refused with a :class:`~hammr.errors.PlanningError` that quotes it;
- words the rules do not know raise :class:`~hammr.language.spec.CommandNotUnderstood`
  carrying a :class:`~hammr.language.spec.Reading` of what was understood, so that a
  language model, if one is configured, may choose among the plans the rules can build that
  agree with it.
"""

from __future__ import annotations

from hammr.errors import PlanningError
from hammr.language.accounting import account, refuse_unsupported
from hammr.language.reading import _not_understood, _reading, _Words, read_words
from hammr.language.spec import CommandNotUnderstood, TaskSpec, canonical_spec
from hammr.language.vocabulary import GRASPABLE, NEGATIONS, REPEATS, check_text, supported, tokens
from hammr.tasks import registry
from hammr.tasks.base import PlanningTask

__all__ = ["parse_command"]


# ========================================================================= commands
def parse_command(text: object) -> TaskSpec:
    """Read a command into a :class:`TaskSpec` by rules, using every word of it.

    Raises:
        CommandNotUnderstood: some words are not in the rules' vocabulary (the error's
            ``reading`` says what was understood).
        PlanningError: the command is empty, too long or not text; or it is ambiguous
            (several tasks or colours), negated, lacks its colour or count, names an object
            only by size or position, or asks for something hammr cannot do (the part is
            quoted). The message says what was not understood and what is supported.
    """
    command = check_text(text, "command", PlanningError)
    toks = tokens(command)
    joined = " ".join(toks)
    if set(toks) & NEGATIONS or " do not " in f" {joined} ":
        raise PlanningError(
            f"Negated commands are not supported ({command!r}): say only what the robot should "
            f"do. {supported()}"
        )
    repeated = set(toks) & REPEATS
    if repeated:
        raise PlanningError(
            f"Repeating an action ({', '.join(sorted(repeated))}) is not supported: give one "
            f"task, once. {supported()}"
        )
    w = read_words(command, toks)
    refuse_unsupported(w)
    task = _task(w)
    spec, used = task.read(w)
    account(w, task, used)
    return canonical_spec(spec)


def _task(w: _Words) -> PlanningTask:
    """The one registered task the object phrases and action words describe."""
    kinds = [m.kind for m in w.mentions if m.kind not in {None, "self", "table", "structure"}]
    verbs = {w.toks[i] for i, r in enumerate(w.roles) if r == "verb"}
    graspable = [k for k in kinds if k in GRASPABLE]
    claimed = [task for task in registry.all_tasks() if task.claims(w)]
    stack_words = verbs & {"stack", "pile", "heap", "build"} or any(
        m.kind == "structure" for m in w.mentions
    )
    if stack_words and not graspable and ("sphere" in kinds or "button" in kinds):
        raise PlanningError(f"Only blocks can be stacked ({w.text!r}). {supported()}")
    if not claimed:
        if "bin" in kinds:
            raise PlanningError(
                "Only the rubbish goes into the bin; say 'put the rubbish in the bin'. "
                + supported()
            )
        if "unknown" in w.roles or any(m.kind is None for m in w.mentions):
            unknown = [t for t, r in zip(w.toks, w.roles, strict=True) if r == "unknown"]
            words = f" (hammr does not know {', '.join(map(repr, unknown))})" if unknown else ""
            raise _not_understood(w, f"it names no object hammr knows{words}")
        raise CommandNotUnderstood(
            f"Could not tell which task {w.text!r} asks for: it names no object hammr knows "
            f"(block, cube, sphere, ball, target, button, rubbish, bin). {supported()}",
            _reading(w),
        )
    if len(claimed) > 1 and "rubbish" in kinds and graspable:
        raise PlanningError(
            f"Only the rubbish goes into the bin ({w.text!r}); blocks and spheres do not. "
            f"{supported()}"
        )
    by_verb = [task for task in claimed if verbs & task.verbs]
    if len(claimed) > 1 and len(by_verb) == 1:
        return by_verb[0]  # "hover over the red block": the one task whose action it names
    if len(claimed) > 1:
        if "rubbish" in kinds and graspable:
            raise PlanningError(
                f"Only the rubbish goes into the bin ({w.text!r}); blocks and spheres do not. "
                f"{supported()}"
            )
        names = " and ".join(task.category.value for task in claimed)
        raise PlanningError(
            f"The command {w.text!r} is ambiguous: it reads as several tasks ({names}). Give one "
            f"task per command. {supported()}"
        )
    return claimed[0]
