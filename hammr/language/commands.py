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

from collections.abc import Sequence

from hammr.colors import COLOR_NAMES
from hammr.errors import PlanningError
from hammr.language.accounting import account, refuse_unsupported
from hammr.language.reading import (
    _in_mentions,
    _Mention,
    _not_understood,
    _reading,
    _verbs_of,
    _Words,
    read_words,
)
from hammr.language.spec import (
    CommandNotUnderstood,
    TaskSpec,
    canonical_spec,
    object_phrase,
)
from hammr.language.vocabulary import (
    _SUPPORTED,
    GRASPABLE,
    NEGATIONS,
    REPEATS,
    STACK_COUNTS,
    VERBS,
    check_text,
    tokens,
)
from hammr.plan import Category

__all__ = ["parse_command"]


C = Category
_COUNTS_TEXT = "2, 3 or 4"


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
            f"do. {_SUPPORTED}"
        )
    repeated = set(toks) & REPEATS
    if repeated:
        raise PlanningError(
            f"Repeating an action ({', '.join(sorted(repeated))}) is not supported: give one "
            f"task, once. {_SUPPORTED}"
        )
    w = read_words(command, toks)
    refuse_unsupported(w)
    category = _category(w)
    spec, used = _BUILDERS[category](w)
    account(w, category, used)
    return canonical_spec(spec)


def _category(w: _Words) -> Category:
    """The one task the object phrases and action words describe."""
    kinds = [m.kind for m in w.mentions if m.kind not in {None, "self", "table", "structure"}]
    verbs = {w.toks[i] for i, r in enumerate(w.roles) if r == "verb"}
    graspable = [k for k in kinds if k in GRASPABLE]
    claimed: list[Category] = []
    if "rubbish" in kinds:
        claimed.append(C.PICK_AND_PLACE)
    if "button" in kinds or "light" in kinds:
        claimed.append(C.PUSH)
    if graspable:
        stacking = bool(verbs & {"stack", "pile", "heap", "build", "arrange"}) or any(
            m.kind == "structure" for m in w.mentions
        )
        if len(graspable) >= 2:
            claimed.append(C.PLACE_ON)
        elif stacking or "each other" in " ".join(w.toks):
            claimed.append(C.STACK)
        elif C.PICK_AND_PLACE not in claimed:
            claimed.append(C.PICK_AND_LIFT)
    coloured_zone = any(m.kind == "zone" and m.colors for m in w.mentions)
    if "sphere" in kinds or (
        ("target" in kinds or coloured_zone) and not graspable and "rubbish" not in kinds
    ):
        claimed.append(C.REACH)
    stack_words = verbs & {"stack", "pile", "heap", "build"} or any(
        m.kind == "structure" for m in w.mentions
    )
    if stack_words and not graspable and ("sphere" in kinds or "button" in kinds):
        raise PlanningError(f"Only blocks can be stacked ({w.text!r}). {_SUPPORTED}")
    if not claimed:
        if "bin" in kinds:
            raise PlanningError(
                "Only the rubbish goes into the bin; say 'put the rubbish in the bin'. "
                + _SUPPORTED
            )
        if "unknown" in w.roles or any(m.kind is None for m in w.mentions):
            unknown = [t for t, r in zip(w.toks, w.roles, strict=True) if r == "unknown"]
            words = f" (hammr does not know {', '.join(map(repr, unknown))})" if unknown else ""
            raise _not_understood(w, f"it names no object hammr knows{words}")
        raise CommandNotUnderstood(
            f"Could not tell which task {w.text!r} asks for: it names no object hammr knows "
            f"(block, cube, sphere, ball, target, button, rubbish, bin). {_SUPPORTED}",
            _reading(w),
        )
    if len(claimed) > 1:
        if C.PICK_AND_PLACE in claimed and graspable:
            raise PlanningError(
                f"Only the rubbish goes into the bin ({w.text!r}); blocks and spheres do not. "
                f"{_SUPPORTED}"
            )
        names = " and ".join(c.value for c in claimed)
        raise PlanningError(
            f"The command {w.text!r} is ambiguous: it reads as several tasks ({names}). Give one "
            f"task per command. {_SUPPORTED}"
        )
    return claimed[0]


# ---------------------------------------------------------------------- builders
def _has_verb(w: _Words, category: Category) -> bool:
    return any(category.value in VERBS.get(w.toks[i], ()) for i in _verbs_of(w))


def _placing(w: _Words) -> bool:
    """Whether an action word puts something somewhere (put, place, set, move, ...)."""
    return bool({w.toks[i] for i in _verbs_of(w)} & _PLACING)


def _grasping(w: _Words) -> bool:
    """Whether an action word asks for a grasp (pick up, lift, hold; not get / move)."""
    return any(
        C.PICK_AND_LIFT.value in VERBS[w.toks[i]] and C.REACH.value not in VERBS[w.toks[i]]
        for i in _verbs_of(w)
    )


def _no_verb(w: _Words, noun: str) -> CommandNotUnderstood:
    return CommandNotUnderstood(
        f"Could not tell what to do with the {noun} in {w.text!r}: no action word hammr "
        f"knows. {_SUPPORTED}",
        _reading(w),
    )


def _colour_of(w: _Words, m: _Mention, noun: str) -> str:
    colours = list(dict.fromkeys(m.colors))
    if len(colours) > 1:
        raise PlanningError(
            f"The command {w.text!r} names several colours ({', '.join(colours)}); name only "
            f"the colour of the object to act on. {_SUPPORTED}"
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
        f"colour of the object to act on. {_SUPPORTED}"
    )


def _no_count(w: _Words) -> None:
    for m in w.mentions:
        if m.count is not None:
            raise PlanningError(
                f"Numbers are only read as the block count of a stack ({w.text!r}); to change "
                "heights or depths, edit the plan after it is made. " + _SUPPORTED
            )
    if "number" in w.roles:
        raise PlanningError(
            f"Numbers are only read as the block count of a stack ({w.text!r}); to change "
            "heights or depths, edit the plan after it is made. " + _SUPPORTED
        )


def _one_object(w: _Words) -> None:
    if "quantifier" in w.roles:
        raise PlanningError(f"Act on one object per command ({w.text!r}). {_SUPPORTED}")


def _reach(w: _Words) -> tuple[TaskSpec, set[int]]:
    if _grasping(w):
        raise PlanningError(
            f"Target spheres are only reached, not grasped ({w.text!r}); say 'reach the red "
            f"target'. {_SUPPORTED}"
        )
    targets = _of_kind(w, {"sphere", "target"}) + [m for m in _of_kind(w, {"zone"}) if m.colors]
    places = [m for m in _of_kind(w, {"zone"}) if not m.colors]  # "the location of"
    if len(targets) == 2 and places:
        raise PlanningError(f"Reach one target per command ({w.text!r}). {_SUPPORTED}")
    targets.sort(key=lambda m: m.start)
    colours = list(dict.fromkeys(c for m in targets for c in m.colors))
    if len(targets) > 1 and len(colours) > 1:
        raise _several_colours(w, colours)
    if len(targets) > 1:
        raise PlanningError(f"Reach one target per command ({w.text!r}). {_SUPPORTED}")
    colour = _colour_of(w, targets[0], "target")
    _no_count(w)
    own = bool(_of_kind(w, {"self"}))  # "put the gripper on the red target"
    if not _has_verb(w, C.REACH) and not (own and _placing(w)):
        raise _no_verb(w, "target")
    spec = TaskSpec(category=C.REACH, color=colour, objects=(f"{colour} sphere",))
    used = _span(targets[0])
    for m in places:
        used |= _span(m)
    if own:
        used |= {i for i in _verbs_of(w) if w.toks[i] in _PLACING}
        used |= {i for i, r in enumerate(w.roles) if r == "on"}
    return spec, used


def _push(w: _Words) -> tuple[TaskSpec, set[int]]:
    if _grasping(w):
        raise PlanningError(f"A button is pressed, not picked up ({w.text!r}). {_SUPPORTED}")
    buttons = _of_kind(w, {"button"})
    lights = _of_kind(w, {"light"})
    bases = [m for m in _of_kind(w, {"plane"}) if m.noun == "base"]
    if len(buttons) == 1 and len(bases) == 1 and bases[0].start > buttons[0].start:
        # "the button with the maroon base": the base's colour is the button's
        if buttons[0].colors and bases[0].colors:
            raise _several_colours(w, [*buttons[0].colors, *bases[0].colors])
        buttons[0].colors = list(bases[0].colors)
        buttons[0].end = max(buttons[0].end, bases[0].end)
        between = {w.toks[i] for i in range(buttons[0].end, bases[0].start)}
        if not between <= {"with", "the", "a", "its", "that", "has"}:
            raise PlanningError(f"Which button does {w.text!r} mean? {_SUPPORTED}")
    if len(lights) > 1:
        raise PlanningError(f"Switch one light per command ({w.text!r}). {_SUPPORTED}")
    button_colours = list(dict.fromkeys(c for m in buttons for c in m.colors))
    if len(buttons) > 1 or len(button_colours) > 1:
        if len(button_colours) > 1:
            raise _several_colours(w, button_colours)
        raise PlanningError(f"Press one button per command ({w.text!r}). {_SUPPORTED}")
    light_verb = any(VERBS.get(w.toks[i]) == frozenset({"light"}) for i in _verbs_of(w))
    if not _has_verb(w, C.PUSH) and not light_verb:
        raise _no_verb(w, "button")
    if not buttons and not light_verb:
        raise PlanningError(
            f"A light is switched by pressing its button ({w.text!r}): say 'press the button "
            f"to turn on the light'. {_SUPPORTED}"
        )
    _no_count(w)
    colour = button_colours[0] if button_colours else None
    used: set[int] = set()
    for m in (*buttons, *lights):
        used |= _span(m)
    spec = TaskSpec(
        category=C.PUSH, color=colour, objects=(object_phrase("button", "button", colour),)
    )
    return spec, used


def _pick_and_lift(w: _Words) -> tuple[TaskSpec, set[int]]:
    objects = _of_kind(w, set(GRASPABLE))
    obj = objects[0]
    if _has_verb(w, C.PUSH) or (_has_verb(w, C.REACH) and not _has_verb(w, C.PICK_AND_LIFT)):
        raise PlanningError(
            f"Blocks can be picked up and lifted, put on another block or stacked, nothing else "
            f"({w.text!r}). {_SUPPORTED}"
        )
    zones = _of_kind(w, {"zone", "target"})
    plane = _of_kind(w, {"plane", "bin"})
    if plane:
        if plane[0].kind == "bin":
            raise PlanningError(
                f"Only the rubbish goes into the bin, not a block ({w.text!r}). {_SUPPORTED}"
            )
        raise PlanningError(
            f"One block is not a stack ({w.text!r}): say 'stack 2 {obj.color or 'red'} blocks' "
            f"for a stack on the target plane, or name the block to put it on. {_SUPPORTED}"
        )
    colours = list(dict.fromkeys([*obj.colors, *(c for z in zones for c in z.colors)]))
    if len(colours) > 1:
        raise _several_colours(w, colours)
    if zones and zones[0].colors:
        raise PlanningError(
            f"The lift target has no colour ({w.text!r}); name the colour of the block: 'pick "
            f"up the red block and lift it to the target'. {_SUPPORTED}"
        )
    _no_count(w)
    _one_object(w)
    noun = "block" if obj.kind == "cube" else obj.noun or "object"
    colour = _colour_of(w, obj, noun)
    if not _has_verb(w, C.PICK_AND_LIFT):
        raise _no_verb(w, noun)
    if not _grasping(w):  # "move the red block into the zone" may slide it along the table
        raise PlanningError(
            f"Say that the {noun} is picked up ({w.text!r}): e.g. 'pick up the {colour} "
            f"{noun} and lift it to the target'. {_SUPPORTED}"
        )
    used = _span(obj)
    for z in zones:
        used |= _span(z)
    phrase = object_phrase(obj.kind or "cube", obj.noun or "cube", colour)
    spec = TaskSpec(
        category=C.PICK_AND_LIFT, color=colour, objects=(phrase,), destination="lift target"
    )
    return spec, used


_PLACING = frozenset(
    {
        "put",
        "place",
        "set",
        "drop",
        "deposit",
        "lay",
        "rest",
        "position",
        "move",
        "stack",
        "pile",
        "heap",
        "transfer",
        "carry",
        "bring",
        "balance",
        "putting",
        "placing",
        "setting",
        "stacking",
    }
)
"""Action words that put an object somewhere (not those that only pick it up)."""


def _place_on(w: _Words) -> tuple[TaskSpec, set[int]]:
    objects = _of_kind(w, set(GRASPABLE))
    if len(objects) > 2:
        raise PlanningError(
            f"Put one block on one other block per command ({w.text!r}). {_SUPPORTED}"
        )
    first, second = objects
    between = [w.roles[i] for i in range(first.end, second.start)]
    over = {w.toks[i] for i in range(first.end, second.start)} & {"over", "above"}
    if "on" not in between and not (over and _placing(w)):
        if set(between) & {"to"}:
            raise PlanningError(
                f"Say 'on' to put one block on another ({w.text!r}): e.g. 'put the "
                f"{first.color or 'red'} block on the {second.color or 'green'} block'. "
                f"{_SUPPORTED}"
            )
        colours = list(dict.fromkeys([*first.colors, *second.colors]))
        if len(colours) > 1:
            raise _several_colours(w, colours)
        raise PlanningError(f"Act on one object per command ({w.text!r}). {_SUPPORTED}")
    if second.count is not None or first.count is not None:
        raise PlanningError(
            f"Put one block on one other block ({w.text!r}); to stack several blocks of one "
            f"colour say 'stack 3 red blocks'. {_SUPPORTED}"
        )
    _no_count(w)
    _one_object(w)
    noun = "block" if first.kind == "cube" else first.noun or "object"
    colour = _colour_of(w, first, noun)
    dest_noun = "block" if second.kind == "cube" else second.noun or "object"
    if len(set(second.colors)) > 1:
        raise _several_colours(w, list(dict.fromkeys(second.colors)))
    if not second.colors:
        raise PlanningError(
            f"The command {w.text!r} does not say which {dest_noun} to put the {colour} "
            f"{noun} on: name its colour, one of: {', '.join(COLOR_NAMES)}."
        )
    if second.colors[0] == colour:
        raise PlanningError(
            f"The {noun} and the {dest_noun} it goes on are both {colour} ({w.text!r}); name "
            f"two colours, or say 'stack 2 {colour} blocks'. {_SUPPORTED}"
        )
    if not _has_verb(w, C.PLACE_ON):
        raise _no_verb(w, noun)
    if not {w.toks[i] for i in _verbs_of(w)} & _PLACING:
        raise PlanningError(
            f"Say where to put the {colour} {noun} ({w.text!r}): e.g. 'put the {colour} "
            f"{noun} on the {second.colors[0]} {dest_noun}'. {_SUPPORTED}"
        )
    spec = TaskSpec(
        category=C.PLACE_ON,
        color=colour,
        objects=(object_phrase(first.kind or "cube", first.noun or "cube", colour),),
        destination=object_phrase(second.kind or "cube", second.noun or "cube", second.colors[0]),
    )
    return spec, _span(first) | _span(second)


def _stack(w: _Words) -> tuple[TaskSpec, set[int]]:
    blocks = _of_kind(w, set(GRASPABLE))
    if any(m.kind == "shape" for m in blocks):
        raise PlanningError(f"Only blocks can be stacked ({w.text!r}). {_SUPPORTED}")
    block = blocks[0]
    places = _of_kind(w, {"plane", "target", "zone"})
    if _of_kind(w, {"bin"}):
        raise PlanningError(f"Only the rubbish goes into the bin ({w.text!r}). {_SUPPORTED}")
    if len(places) > 1:
        raise PlanningError(f"Give one destination ({w.text!r}). {_SUPPORTED}")
    place_colours = [c for p in places for c in p.colors if c not in {"green", "lime"}]
    colours = list(dict.fromkeys([*block.colors, *place_colours]))
    if len(colours) > 1:
        raise _several_colours(w, colours)
    _one_object(w)
    colour = _colour_of(w, block, "blocks")
    numbers = [m.count for m in w.mentions if m.count is not None]
    loose = [i for i, r in enumerate(w.roles) if r == "number" and not _in_mentions(w, i)]
    if len(numbers) != 1 or loose:
        raise PlanningError(
            f"Say how many {colour} blocks to stack, once ({w.text!r}): {_COUNTS_TEXT}; e.g. "
            f"'stack 3 {colour} blocks'."
        )
    if not _has_verb(w, C.STACK):
        raise _no_verb(w, "blocks")
    value = numbers[0]
    assert value is not None
    if value != int(value) or int(value) not in STACK_COUNTS:
        raise PlanningError(
            f"A stack can have {_COUNTS_TEXT} blocks; the command asks for {value:g}."
        )
    used = _span(block)
    for p in places:
        used |= _span(p)
    spec = TaskSpec(
        category=C.STACK,
        color=colour,
        count=int(value),
        objects=(f"{colour} cube",),
        destination="target plane",
    )
    return spec, used


def _rubbish(w: _Words) -> tuple[TaskSpec, set[int]]:
    rubbish = _of_kind(w, {"rubbish"})
    bins = _of_kind(w, {"bin"})
    colours = [c for m in rubbish for c in m.colors if c != "silver"]
    if colours or any(m.colors for m in bins):
        raise PlanningError(
            f"The rubbish is chosen by what it is, not by colour ({w.text!r}); say 'put the "
            "rubbish in the bin'."
        )
    before_bin = (
        [w.toks[i] for i in range(bins[0].start) if w.roles[i] != "determiner"] if bins else []
    )
    if before_bin and before_bin[-1] in {"of", "from", "out", "off"}:
        raise PlanningError(
            f"The rubbish only goes into the bin ({w.text!r}); say 'put the rubbish in the "
            f"bin'. {_SUPPORTED}"
        )
    if bins and bins[0].start < rubbish[0].start:
        raise PlanningError(
            f"Only the rubbish goes into the bin ({w.text!r}); say 'put the rubbish in the "
            f"bin'. {_SUPPORTED}"
        )
    if len(rubbish) > 1 and not (len(rubbish) == 2 and bins == []):
        raise PlanningError(f"There is one piece of rubbish ({w.text!r}). {_SUPPORTED}")
    if any(m.count is not None for m in w.mentions) or "number" in w.roles:
        raise PlanningError(f"There is one piece of rubbish; give no number ({w.text!r}).")
    verbs = [w.toks[i] for i in _verbs_of(w)]
    dispose = any(VERBS.get(v) == frozenset({"pick_and_place"}) or v == "rid" for v in verbs)
    if not verbs:
        raise CommandNotUnderstood(
            f"Could not tell what to do with the rubbish in {w.text!r}. {_SUPPORTED}",
            _reading(w),
        )
    if not bins and not dispose:
        raise PlanningError(
            f"Say where the rubbish goes ({w.text!r}): e.g. 'put the rubbish in the bin'."
        )
    used: set[int] = set()
    for m in (*rubbish, *bins):
        used |= _span(m)
    spec = TaskSpec(category=C.PICK_AND_PLACE, color=None, objects=("rubbish",), destination="bin")
    return spec, used


_BUILDERS = {
    C.REACH: _reach,
    C.PUSH: _push,
    C.PICK_AND_LIFT: _pick_and_lift,
    C.PLACE_ON: _place_on,
    C.STACK: _stack,
    C.PICK_AND_PLACE: _rubbish,
}
