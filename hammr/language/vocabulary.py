"""The words the rules know, by what they do in a command; text checks and tokens.

Every word of a command must be one of these to be used: an object noun (with its kind), an
action verb (with the task categories it can belong to), a preposition, a particle, a
determiner or courtesy word, a number. Words that name something hammr knows it cannot do (a
rotation, a tool, a drawer, a direction, a spatial relation) are listed too, so that a command
asking for them is refused with the part named instead of planned without it. Colour words are
:mod:`hammr.colors`, the one colour vocabulary of the library.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from hammr.tasks import registry

__all__ = [
    "BASE_NOUNS",
    "CARRY_VERBS",
    "GRASP_VERBS",
    "LIFT_VERBS",
    "MAX_COMMAND_LENGTH",
    "NOUNS",
    "NOUN_COMPOUNDS",
    "PLACING",
    "PUT_VERBS",
    "STACK_COUNTS",
    "STACK_VERBS",
    "UNKNOWN_COLOURS",
    "VERBS",
    "check_text",
    "supported",
    "tokens",
]

MAX_COMMAND_LENGTH = 300
"""Longest command or edit request accepted, characters."""

STACK_COUNTS = (2, 3, 4)
"""How many blocks a stack may have (the scene holds four of the target colour)."""

_NUMBER_WORDS = {
    "zero": 0,
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "eleven": 11,
    "twelve": 12,
    "fifteen": 15,
    "twenty": 20,
    "pair": 2,
}
_ORDINALS = {
    "first": 1,
    "second": 2,
    "third": 3,
    "fourth": 4,
    "fifth": 5,
    "sixth": 6,
    "seventh": 7,
    "eighth": 8,
    "ninth": 9,
    "tenth": 10,
}

# ============================================================================ nouns
# kind: cube (blocks), shape (other small graspable objects, kept by name), sphere, target,
# button, light, rubbish, bin, plane, zone (a lift goal), self (the robot's own parts),
# structure (a stack / tower as a word), table, tool, unsupported (objects of tasks hammr
# has not got), tomato.
BASE_NOUNS: dict[str, str] = {
    **dict.fromkeys(("block", "blocks", "cube", "cubes", "brick", "bricks"), "cube"),
    **dict.fromkeys(
        (
            "star",
            "stars",
            "cylinder",
            "cylinders",
            "prism",
            "prisms",
            "triangle",
            "triangles",
            "moon",
            "moons",
            "cross",
            "heart",
            "hexagon",
            "pentagon",
            "shape",
            "shapes",
            "object",
            "objects",
            "item",
            "items",
            "toy",
            "cuboid",
        ),
        "shape",
    ),
    **dict.fromkeys(("sphere", "spheres", "ball", "balls", "orb", "orbs"), "sphere"),
    **dict.fromkeys(("target", "targets"), "target"),
    **dict.fromkeys(("button", "buttons", "switch", "pushbutton"), "button"),
    **dict.fromkeys(
        ("light", "lights", "led", "leds", "lamp", "bulb", "lightbulb", "indicator"), "light"
    ),
    **dict.fromkeys(("rubbish", "trash", "garbage", "litter", "waste", "junk", "paper"), "rubbish"),
    **dict.fromkeys(("bin", "bins", "basket", "dustbin", "wastebasket", "trashcan"), "bin"),
    **dict.fromkeys(("plane", "platform", "pad", "square", "base"), "plane"),
    **dict.fromkeys(
        (
            "zone",
            "goal",
            "marker",
            "area",
            "region",
            "position",
            "location",
            "spot",
            "air",
            "height",
        ),
        "zone",
    ),
    **dict.fromkeys(
        ("gripper", "arm", "hand", "fingers", "claw", "effector", "robot", "tool"), "self"
    ),
    **dict.fromkeys(("tower", "stack", "pile", "heap", "column"), "structure"),
    **dict.fromkeys(("table", "floor", "ground", "surface", "tabletop", "desk"), "table"),
    **dict.fromkeys(
        (
            "stick",
            "hook",
            "spatula",
            "sponge",
            "cloth",
            "towel",
            "rag",
            "brush",
            "broom",
            "knife",
            "spoon",
            "hammer",
            "screwdriver",
            "tongs",
            "rod",
            "pen",
        ),
        "tool",
    ),
    **dict.fromkeys(
        (
            "drawer",
            "drawers",
            "door",
            "cupboard",
            "cabinet",
            "lid",
            "jar",
            "bottle",
            "cup",
            "mug",
            "glass",
            "faucet",
            "window",
            "microwave",
            "oven",
            "fridge",
            "laptop",
            "phone",
            "lever",
            "knob",
            "handle",
            "peg",
            "hole",
            "shelf",
            "rack",
            "wine",
            "water",
            "saucepan",
            "pan",
            "pot",
            "umbrella",
            "book",
            "box",
            "plate",
            "bowl",
            "tray",
            "container",
            "socket",
            "plug",
            "charger",
            "blanket",
            "shoe",
            "shoes",
            "bread",
            "toilet",
            "seat",
            "chair",
            "valve",
            "dial",
            "slider",
            "puzzle",
            "sorter",
            "rope",
            "cable",
            "wall",
            "hanger",
        ),
        "unsupported",
    ),
    **dict.fromkeys(("tomato", "tomatoes"), "tomato"),
}
"""The nouns every task shares, word -> kind (a task may add its own: ``PlanningTask.nouns``)."""

NOUN_COMPOUNDS: dict[tuple[str, str], str] = {
    ("lift", "target"): "zone",
    ("lift", "zone"): "zone",
    ("target", "zone"): "zone",
    ("target", "area"): "zone",
    ("target", "position"): "zone",
    ("target", "location"): "zone",
    ("target", "region"): "zone",
    ("goal", "position"): "zone",
    ("goal", "zone"): "zone",
    ("goal", "location"): "zone",
    ("goal", "region"): "zone",
    ("target", "plane"): "plane",
    ("target", "square"): "plane",
    ("target", "platform"): "plane",
    ("target", "pad"): "plane",
    ("trash", "can"): "bin",
    ("garbage", "can"): "bin",
    ("rubbish", "bin"): "bin",
    ("waste", "bin"): "bin",
    ("trash", "bin"): "bin",
    ("garbage", "bin"): "bin",
    ("waste", "basket"): "bin",
    ("waste", "paper"): "rubbish",
    ("crumpled", "paper"): "rubbish",
    ("silver", "paper"): "rubbish",
    ("end", "effector"): "self",
    ("light", "bulb"): "light",
    ("light", "switch"): "button",
    ("push", "button"): "button",
    ("target", "height"): "zone",
    ("lift", "height"): "zone",
    ("tool", "centre"): "self",
    ("tool", "center"): "self",
    ("tool", "tip"): "self",
    ("gripper", "tip"): "self",
    ("gripper", "fingers"): "self",
    ("goal", "ball"): "target",
    ("goal", "sphere"): "target",
    ("target", "ball"): "target",
    ("target", "sphere"): "target",
}
"""Two-word nouns (read before single words) -> kind."""

GRASPABLE = frozenset({"cube", "shape"})
"""Kinds of objects the arm can pick up and place (blocks, and other small objects by name)."""


# ============================================================================ verbs
# A task lists the action words that may ask for it (``PlanningTask.verbs``); these groups are
# the words several tasks share.
GRASP_VERBS = frozenset(
    {
        "pick",
        "grab",
        "grasp",
        "take",
        "hold",
        "fetch",
        "seize",
        "collect",
        "picking",
        "grabbing",
        "grasping",
        "taking",
    }
)
"""Words that ask for a grasp."""
LIFT_VERBS = frozenset({"lift", "raise", "lifting", "raising"})
CARRY_VERBS = frozenset({"get", "move", "bring", "carry", "transfer"})
"""Words that move the tool or a held object somewhere (also reaching: "move to the target")."""
PUT_VERBS = frozenset(
    {
        "put",
        "place",
        "set",
        "drop",
        "deposit",
        "lay",
        "rest",
        "position",
        "putting",
        "placing",
        "setting",
        "release",
        "let",
    }
)
"""Words that put a held object down somewhere."""
STACK_VERBS = frozenset({"stack", "pile", "heap", "stacking", "build", "arrange", "balance"})
LIGHT_VERBS = frozenset({"turn", "switch", "illuminate", "light", "turning", "switching", "turns"})
"""Words that switch a light (done by pressing its button): their category is ``"light"``."""

PLACING = frozenset(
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


def _verb_table() -> dict[str, frozenset[str]]:
    table: dict[str, frozenset[str]] = {}
    for task in registry.all_tasks():
        for word in task.verbs:
            table[word] = table.get(word, frozenset()) | {task.category.value}
    for word in LIGHT_VERBS:
        table[word] = table.get(word, frozenset()) | {"light"}
    return table


def _noun_table() -> dict[str, str]:
    table = dict(BASE_NOUNS)
    for task in registry.all_tasks():
        for word, kind in task.nouns.items():
            table.setdefault(word, kind)
    return table


VERBS: Mapping[str, frozenset[str]] = registry.Derived(_verb_table)
"""Each action word -> the kinds of the registered tasks it may ask for (``"light"`` for
switching a light)."""
NOUNS: Mapping[str, str] = registry.Derived(_noun_table)
"""Each object noun -> its kind: :data:`BASE_NOUNS` and the registered tasks' own nouns."""

LIGHT_PARTICLES = frozenset({"on", "off", "up"})
"""Words that make "turn" / "switch" / "light" an action on a light ("turn on", "light up")."""

PARTICLES = frozenset(
    {"up", "down", "over", "away", "out", "off", "go", "high", "upward", "upwards", "aloft"}
)
"""Words that complete a verb ("pick up", "set down", "throw away", "let go")."""

# ===================================================================== prepositions
ON = frozenset({"on", "onto", "upon", "atop"})
"""Prepositions that put one object on another ("on top of" is read as one)."""
TO = frozenset({"to", "into", "in", "inside", "at", "toward", "towards", "over", "above", "up"})
"""Prepositions of a destination."""
OF = frozenset({"of", "out", "from", "with", "for", "by"})
"""Prepositions that join words without naming a destination."""

SPATIAL = frozenset(
    {
        "next",
        "beside",
        "besides",
        "behind",
        "near",
        "nearby",
        "between",
        "under",
        "below",
        "underneath",
        "beneath",
        "around",
        "across",
        "along",
        "past",
        "through",
        "against",
        "alongside",
        "closer",
        "farther",
        "further",
        "apart",
        "front",
        "opposite",
    }
)
"""Spatial relations hammr cannot bring about ("next to", "behind", "in front of")."""

DIRECTIONS = frozenset(
    {
        "left",
        "right",
        "forward",
        "forwards",
        "backward",
        "backwards",
        "back",
        "sideways",
        "clockwise",
        "counterclockwise",
        "anticlockwise",
        "north",
        "south",
        "east",
        "west",
        "leftward",
        "rightward",
        "degrees",
        "degree",
        "upside",
        "horizontally",
        "vertically",
        "downward",
        "downwards",
    }
)
"""Directions and angles: hammr's tasks take none."""

UNSUPPORTED_ACTIONS: dict[str, str] = {
    **dict.fromkeys(
        ("rotate", "rotating", "spin", "spinning", "twist", "twisting", "reorient", "turn"),
        "rotating",
    ),
    **dict.fromkeys(("flipping", "tilt", "tilting", "tip", "roll", "rolling"), "tilting"),
    **dict.fromkeys(("open", "opening", "unlock"), "opening"),
    **dict.fromkeys(("close", "closing", "shut", "lock"), "closing"),
    **dict.fromkeys(("pour", "pouring", "fill", "filling", "empty", "emptying"), "pouring"),
    **dict.fromkeys(("wipe", "wiping", "sweep", "sweeping", "scrub", "wash", "polish"), "wiping"),
    **dict.fromkeys(
        ("slide", "sliding", "drag", "dragging", "pull", "pulling", "nudge", "kick"),
        "sliding",
    ),
    **dict.fromkeys(
        ("insert", "inserting", "plug", "unplug", "screw", "unscrew", "hang", "hanging"),
        "inserting or hanging",
    ),
    **dict.fromkeys(("fold", "unfold", "stir", "scoop", "cut", "peel", "squeeze"), "handling"),
    **dict.fromkeys(("shake", "shaking", "wave", "waving", "knock", "topple"), "shaking"),
    **dict.fromkeys(("use", "using", "wield"), "tool use"),
    **dict.fromkeys(("align", "sort", "swap", "exchange", "separate", "unstack"), "rearranging"),
    **dict.fromkeys(("line", "spread", "scatter", "rearrange", "order", "group"), "rearranging"),
    **dict.fromkeys(("write", "draw", "erase", "paint"), "drawing"),
    **dict.fromkeys(("water", "flush", "hammer", "weigh", "measure", "count"), "handling"),
    **dict.fromkeys(("give", "hand", "return", "replace"), "handing over"),
    **dict.fromkeys(("follow", "trace", "circle", "wander"), "following a path"),
    **dict.fromkeys(
        ("slowly", "gently", "carefully", "quickly", "fast", "rapidly", "faster", "slower"),
        "choosing a speed in words (the speeds are set by the robot and shown in the grounded "
        "plan)",
    ),
}
"""Action words of tasks hammr cannot do -> what that is, for the refusal."""

UNKNOWN_COLOURS = frozenset(
    {
        "gold",
        "golden",
        "brown",
        "beige",
        "tan",
        "khaki",
        "indigo",
        "turquoise",
        "lavender",
        "amber",
        "bronze",
        "copper",
        "coral",
        "cream",
        "ivory",
        "mint",
        "peach",
        "plum",
        "ruby",
        "salmon",
        "emerald",
        "jade",
        "lilac",
        "mauve",
        "mustard",
        "ochre",
        "charcoal",
        "chartreuse",
        "cerulean",
        "cobalt",
        "sapphire",
        "tangerine",
        "lemon",
        "sand",
        "brass",
        "blond",
        "blonde",
        "auburn",
        "ebony",
        "pearl",
        "burgundyish",
        "grey-blue",
        "multicoloured",
        "multicolored",
        "rainbow",
        "transparent",
        "clear",
        "striped",
        "dotted",
        "reddish",
        "bluish",
        "greenish",
        "yellowish",
        "pinkish",
        "purplish",
    }
)
"""Colour words that are not among hammr's 20 (each refused by name)."""

NEUTRAL_ADJECTIVES = frozenset(
    {
        "small",
        "little",
        "tiny",
        "cubic",
        "coloured",
        "colored",
        "plastic",
        "wooden",
        "solid",
        "single",
        "lone",
        "square",
        "round",
        "spherical",
        "toy",
        "vertical",
        "crumpled",
        "piece",
        "panda",
        "franka",
        "robot's",
        "robotic",
    }
)
"""Adjectives that describe without choosing among objects (every block here is small)."""

DISCRIMINATING = frozenset(
    {
        "big",
        "bigger",
        "biggest",
        "large",
        "larger",
        "largest",
        "tall",
        "taller",
        "tallest",
        "short",
        "shorter",
        "smaller",
        "smallest",
        "other",
        "another",
        "same",
        "different",
        "nearest",
        "closest",
        "farthest",
        "furthest",
        "leftmost",
        "rightmost",
        "middle",
        "top",
        "bottom",
        "last",
        "grasped",
        "held",
        "remaining",
        "second",
        "third",
    }
)
"""Words that choose an object by something other than its colour: hammr cannot."""

NEGATIONS = frozenset(
    {"not", "don't", "dont", "never", "no", "without", "avoid", "nor", "can't", "cannot", "except"}
)
REPEATS = frozenset({"twice", "thrice", "again", "repeatedly", "times"})

DETERMINERS = frozenset(
    {"the", "a", "an", "this", "that", "these", "those", "its", "their", "your", "my", "our"}
)
COURTESY = frozenset(
    {
        "please",
        "kindly",
        "now",
        "just",
        "you",
        "could",
        "can",
        "would",
        "will",
        "i",
        "want",
        "like",
        "me",
        "so",
        "ok",
        "okay",
        "hey",
        "thanks",
        "thank",
        "let's",
        "lets",
        "us",
        "we",
        "should",
        "need",
        "must",
        "try",
        "ahead",
        "then",
        "first",
        "next",
        "finally",
        "afterwards",
        "also",
        "task",
        "your",
        "is",
        "be",
        "able",
        "i'd",
        "i'm",
        "you're",
        "lying",
        "located",
        "sitting",
        "standing",
        "found",
    }
)
"""Words of courtesy and sequence that carry no task content."""
CONJUNCTIONS = frozenset({"and", "then", ",", "after", "before", "once", "while", "which"})
PRONOUNS = frozenset({"it", "them", "one", "itself", "each", "other"})


def supported() -> str:
    """What the registered tasks do, each with an example: the end of every refusal."""
    parts = [task.summary for task in registry.all_tasks()]
    listed = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + ", and " + parts[-1]
    return f"Supported: {listed}."


def check_text(text: object, what: str, error: type[Exception], hint: str = "") -> str:
    """The stripped text, or ``error`` when it is not one line of 1-300 printable characters."""
    if not isinstance(text, str):
        raise error(f"The {what} must be text (str), not {type(text).__name__}.")
    stripped = text.strip()
    if not stripped:
        raise error(f"The {what} is empty. {hint or supported()}")
    if len(stripped) > MAX_COMMAND_LENGTH:
        raise error(
            f"The {what} is {len(stripped)} characters long; at most {MAX_COMMAND_LENGTH} are "
            "accepted. Say one task in one sentence."
        )
    if any(not ch.isprintable() for ch in stripped):
        raise error(f"The {what} contains control characters; give plain text on one line.")
    return stripped


_TOKEN = re.compile(r"[a-z]+(?:'[a-z]+)?|\d+(?:\.\d+)?|[,;]")


_KEEP_APOSTROPHE = frozenset({"let's", "i'd", "i'm", "you're", "don't", "can't", "robot's"})


def tokens(text: str) -> list[str]:
    """Lower-case words, numbers and clause marks (``,``) of ``text``; hyphens split words and
    a possessive ``'s`` is dropped ("the red sphere's position")."""
    text = text.lower().replace("\u2019", "'").replace("-", " ").replace("_", " ")
    out = []
    for t in _TOKEN.findall(text):
        if t.endswith("'s") and t not in _KEEP_APOSTROPHE:
            t = t[:-2]
        out.append(t)
    return out


def number(word: str) -> float | None:
    """The value of a number word or numeral, or ``None``."""
    if re.fullmatch(r"\d+(?:\.\d+)?", word):
        return float(word)
    value = _NUMBER_WORDS.get(word)
    return None if value is None else float(value)
