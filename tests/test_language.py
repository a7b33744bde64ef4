"""Rules that read commands and edit requests (hammr.language)."""

from __future__ import annotations

import pytest

from hammr.colors import COLOR_NAMES
from hammr.errors import EditError, PlanningError
from hammr.language import (
    CommandNotUnderstood,
    EditNotUnderstood,
    ParameterEdit,
    StepEdit,
    TaskSpec,
    canonical_spec,
    parse_command,
    parse_edits,
)
from hammr.plan import Category

R, PU, PL, PP, ST, PO = (
    Category.REACH,
    Category.PUSH,
    Category.PICK_AND_LIFT,
    Category.PICK_AND_PLACE,
    Category.STACK,
    Category.PLACE_ON,
)

# (command, category, colour, count): phrasings written for these tests.
PHRASINGS = [
    # reach
    ("reach the red target", R, "red", 1),
    ("Reach the maroon target.", R, "maroon", 1),
    ("touch the blue ball", R, "blue", 1),
    ("go to the green sphere", R, "green", 1),
    ("move the gripper to the lime target", R, "lime", 1),
    ("approach the navy orb", R, "navy", 1),
    ("Please reach for the yellow ball!", R, "yellow", 1),
    ("get to the cyan target", R, "cyan", 1),
    ("navigate to the magenta sphere", R, "magenta", 1),
    ("REACH THE SILVER TARGET", R, "silver", 1),
    ("head over to the light grey ball", R, "silver", 1),
    ("touch the sky-blue sphere", R, "azure", 1),
    # push
    ("push the maroon button", PU, "maroon", 1),
    ("Press the teal button", PU, "teal", 1),
    ("tap the button", PU, None, 1),
    ("hit the navy button", PU, "navy", 1),
    ("press down on the olive button", PU, "olive", 1),
    ("click the violet button", PU, "violet", 1),
    ("could you push the dark blue button?", PU, "navy", 1),
    ("poke the grey button", PU, "gray", 1),
    ("activate the fuchsia button", PU, "magenta", 1),
    ("Push   the  BUTTON", PU, None, 1),
    # pick and lift
    ("pick up the red block and lift it up to the target", PL, "red", 1),
    ("grab the crimson cube and raise it", PL, "red", 1),
    ("lift the teal block", PL, "teal", 1),
    ("pick-up the orange cube", PL, "orange", 1),
    ("take the rose block and hold it up at the target", PL, "rose", 1),
    ("raise the azure cube to the lift target", PL, "azure", 1),
    ("grasp the pink block and lift it", PL, "rose", 1),
    ("fetch the white cube and lift it up", PL, "white", 1),
    ("Pick up the SCARLET brick, then lift it.", PL, "red", 1),
    ("grab the burgundy cube and hoist it", PL, "maroon", 1),
    ("seize the aqua block", PL, "cyan", 1),
    # rubbish into the bin
    ("put rubbish in bin", PP, None, 1),
    ("put the rubbish in the bin", PP, None, 1),
    ("throw away the trash", PP, None, 1),
    ("drop the litter into the basket", PP, None, 1),
    ("dispose of the garbage", PP, None, 1),
    ("put the crumpled paper in the trash can", PP, None, 1),
    ("bin the rubbish", PP, None, 1),
    ("place the waste in the dustbin", PP, None, 1),
    ("move the junk to the bin", PP, None, 1),
    ("Can you put the silver paper into the wastebasket?", PP, None, 1),
    ("toss the garbage in the garbage can", PP, None, 1),
    # stack
    ("stack 2 red blocks", ST, "red", 2),
    ("stack three green blocks", ST, "green", 3),
    ("Stack 4 purple cubes.", ST, "purple", 4),
    ("pile two yellow cubes", ST, "yellow", 2),
    ("build a tower of 4 blue blocks", ST, "blue", 4),
    ("stack 3 black blocks on the green plane", ST, "black", 3),
    ("put 2 white blocks on top of each other", ST, "white", 2),
    ("stack a pair of gray cubes", ST, "gray", 2),
    ("stack 3 sky blue blocks on the target", ST, "azure", 3),
    ("stack 2 dark red blocks", ST, "maroon", 2),
    ("stack 2 lime green cubes", ST, "lime", 2),
    ("heap four olive bricks on the light green platform", ST, "olive", 4),
    ("stack 3 navy-blue cubes onto the target plane", ST, "navy", 3),
    ("Please stack FOUR teal blocks.", ST, "teal", 4),
    ("stack 2 grey blocks on the pad", ST, "gray", 2),
    ("stack three dark green cubes", ST, "green", 3),
    # in a stack, "the green target" / "green plane" is the destination, not a block colour
    ("arrange 3 maroon blocks in a vertical stack on the green target", ST, "maroon", 3),
    ("stack 2 red blocks on the green target", ST, "red", 2),
    ("stack 4 lime cubes on the light green target plane", ST, "lime", 4),
    ("stack 2 blue blocks onto the green target area", ST, "blue", 2),
    ("pile 3 green blocks on the green plane", ST, "green", 3),
    # one block on another
    ("put the red block on the green block", PO, "red", 1),
    ("pick up the red block and put it on the blue block", PO, "red", 1),
    ("stack the lime cube on top of the navy cube", PO, "lime", 1),
    # push a block along the table onto a flat target
    ("push the red block to the green target", Category("slide"), "red", 1),
    ("slide the blue cube onto the yellow target", Category("slide"), "blue", 1),
    ("shove the red block over to the target", Category("slide"), "red", 1),
]


def test_at_least_sixty_phrasings_cover_every_category() -> None:
    assert len(PHRASINGS) >= 60
    assert {c for _, c, _, _ in PHRASINGS} == set(Category)


@pytest.mark.parametrize(("command", "category", "color", "count"), PHRASINGS)
def test_phrasings(command: str, category: Category, color: str | None, count: int) -> None:
    spec = parse_command(command)
    assert (spec.category, spec.color, spec.count) == (category, color, count)


@pytest.mark.parametrize("color", COLOR_NAMES)
def test_all_twenty_colours_in_every_coloured_category(color: str) -> None:
    assert parse_command(f"reach the {color} target").objects == (f"{color} sphere",)
    assert parse_command(f"push the {color.upper()} button").objects == (f"{color} button",)
    lifted = parse_command(f"pick up the {color} block and lift it up to the target")
    assert lifted.objects == (f"{color} cube",)
    assert lifted.destination == "lift target"
    stacked = parse_command(f"stack 3 {color} blocks")
    assert (stacked.color, stacked.count, stacked.destination) == (color, 3, "target plane")


def test_objects_and_destinations_are_canonical_phrases() -> None:
    assert parse_command("put the trash in the basket") == TaskSpec(
        category=PP, color=None, count=1, objects=("rubbish",), destination="bin"
    )
    assert parse_command("touch the red ball").destination is None


@pytest.mark.parametrize(
    "command",
    [
        "dance",
        "what time is it?",
        "the red block",
        "shove the button",
        "juggle the blue sphere",
    ],
)
def test_not_understood(command: str) -> None:
    with pytest.raises(CommandNotUnderstood, match="Supported"):
        parse_command(command)


@pytest.mark.parametrize(
    ("command", "why"),
    [
        ("stack the green blocks", "how many"),
        ("stack 5 red blocks", "2, 3 or 4"),
        ("stack 1 red block", "2, 3 or 4"),
        ("stack 2.5 red blocks", "2, 3 or 4"),
        ("stack 2 3 red blocks", "how many"),
        ("push the red block", "picked up"),
        ("lift the red ball", "not grasped"),
        ("stack 2 red balls", "Only blocks"),
        ("reach the target", "which target"),
        ("pick up the block", "which block"),
        ("stack 3 blocks", "which blocks"),
        ("put the red block in the bin", "Only the rubbish"),
        ("put the bin on the table", "Only the rubbish"),
        ("don't push the red button", "Negated"),
        ("do not stack 2 red blocks", "Negated"),
        ("reach the red target, not the blue one", "Negated"),
        ("push the red button and stack 2 blue blocks", "ambiguous"),
        ("reach the red target and push the button", "ambiguous"),
        ("pick up the red block and put it on the red block", "both red"),
        ("put the red block on the block", "which block"),
        ("put the red block to the green block", "Say 'on'"),
        ("pick up the trash", "where"),
        ("put the red rubbish in the bin", "not by colour"),
        ("reach the dark orange target", "not one of the 20 colours"),
        ("lift the red cube 20 cm", "Numbers"),
        ("pick up 2 red blocks", "Numbers"),
        ("pick up both red blocks", "one object"),
        ("press the red button and hold it up", "pressed, not picked up"),
        ("push the button twice", "Repeating"),
        ("pick up the red and blue blocks", "several colours"),
        ("stack the red and green blocks", "several colours"),
        ("stack 3 red and green blocks on the green target", "several colours"),
        ("stack 3 red blocks on the blue target", "several colours"),
        ("stack 3 blocks on the green target", "which blocks"),
        ("reach the red target 3 times", "Repeating"),
    ],
)
def test_rejections_say_why(command: str, why: str) -> None:
    with pytest.raises(PlanningError, match=why) as info:
        parse_command(command)
    assert not isinstance(info.value, CommandNotUnderstood)


@pytest.mark.parametrize("bad", [None, 3, b"stack 2 red blocks", ["reach the red target"]])
def test_non_text_input(bad: object) -> None:
    with pytest.raises(PlanningError, match="must be text"):
        parse_command(bad)


@pytest.mark.parametrize("bad", ["", "   ", "\n\t"])
def test_empty_input(bad: str) -> None:
    with pytest.raises(PlanningError, match="empty"):
        parse_command(bad)


def test_very_long_and_control_character_input() -> None:
    with pytest.raises(PlanningError, match="at most 300"):
        parse_command("stack 2 red blocks " + "very " * 80)
    with pytest.raises(PlanningError, match="control characters"):
        parse_command("stack 2 red\x00 blocks")


# ------------------------------------------------------------------ canonical specs
def test_canonical_spec_accepts_synonyms_and_normalises() -> None:
    spec = TaskSpec(category=PL, color="red", objects=("red block",), destination="target zone")
    assert canonical_spec(spec) == parse_command("pick up the red cube")
    raw = {"category": "pick_and_place", "objects": ["crumpled paper"], "destination": "basket"}
    assert canonical_spec(raw).objects == ("rubbish",)


@pytest.mark.parametrize(
    "spec",
    [
        {"category": "stack", "color": "red", "count": 7, "objects": ["red cube"]},
        {"category": "stack", "color": "red", "count": 2, "objects": ["blue cube"]},
        {"category": "reach", "color": None, "objects": ["sphere"]},
        {"category": "reach", "color": "red", "objects": ["red sphere"], "destination": "bin"},
        {"category": "pick_and_lift", "color": "red", "objects": ["red ball"]},
        {"category": "pick_and_place", "color": "red", "objects": ["rubbish"]},
        {"category": "pick_and_place", "objects": ["rubbish"], "destination": "table"},
        {"category": "push", "color": "chartreuse", "objects": ["button"]},
        {"category": "fly", "objects": ["bird"]},
        {"category": "pick_and_lift", "color": "red", "objects": ["red cube", "blue cube"]},
        "stack 2 red blocks",
    ],
)
def test_canonical_spec_rejects(spec: object) -> None:
    with pytest.raises(PlanningError):
        canonical_spec(spec)


# ============================================================================ edits
STACK_PARAMS = ["approach_height", "grasp_offset", "lift_height", "drop_height", "stack_clearance"]


def _p(parameter: str, op: str, value: float, unit: str = "m") -> ParameterEdit:
    return ParameterEdit(parameter=parameter, op=op, value=value, unit=unit)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("increase grasp offset to 0.02m", [_p("grasp_offset", "set", 0.02)]),
        ("set approach height to 12 cm", [_p("approach_height", "set", 12, "cm")]),
        ("lower the approach height by 2 cm", [_p("approach_height", "decrease", 2, "cm")]),
        ("make the lift 5 cm higher", [_p("lift_height", "increase", 5, "cm")]),
        ("grasp offset 1.5 cm", [_p("grasp_offset", "set", 1.5, "cm")]),
        ("drop height = 5 mm", [_p("drop_height", "set", 5, "mm")]),
        ("Approach_height to 0.12 m", [_p("approach_height", "set", 0.12)]),
        ("lift-height: 12 centimetres", [_p("lift_height", "set", 12, "cm")]),
        ("set the spacing to 5.5 mm", [_p("stack_clearance", "set", 5.5, "mm")]),
        ("stack clearance 1 cm", [_p("stack_clearance", "set", 1, "cm")]),
        ("two centimetres lower approach", [_p("approach_height", "decrease", 2, "cm")]),
        ("reduce the grip by three millimetres", [_p("grasp_offset", "decrease", 3, "mm")]),
        (
            "raise approach height by 1cm and decrease grasp offset by 2 mm",
            [_p("approach_height", "increase", 1, "cm"), _p("grasp_offset", "decrease", 2, "mm")],
        ),
        (
            "increase the approach height and lift height by 2 cm",
            [_p("approach_height", "increase", 2, "cm"), _p("lift_height", "increase", 2, "cm")],
        ),
        (
            "set approach and lift height to 10 cm",
            [_p("approach_height", "set", 10, "cm"), _p("lift_height", "set", 10, "cm")],
        ),
        ("remove step 7", [StepEdit(op="remove", step=7)]),
        ("skip the third step", [StepEdit(op="remove", step=3)]),
        ("delete step number 25", [StepEdit(op="remove", step=25)]),
        (
            "remove steps 9 and 17",
            [StepEdit(op="remove", step=9), StepEdit(op="remove", step=17)],
        ),
        ("reset parameters", [StepEdit(op="reset_parameters")]),
        ("reset all parameters to defaults", [StepEdit(op="reset_parameters")]),
        ("restore the defaults", [StepEdit(op="reset_parameters")]),
        ("reset step 4", [StepEdit(op="reset_parameters", step=4)]),
        (
            "set approach height to 12 cm, then remove step 25",
            [_p("approach_height", "set", 12, "cm"), StepEdit(op="remove", step=25)],
        ),
    ],
)
def test_edit_grammar(text: str, expected: list[ParameterEdit | StepEdit]) -> None:
    assert parse_edits(text, STACK_PARAMS) == expected


def test_parameter_edit_converts_units() -> None:
    assert _p("grasp_offset", "set", 15, "mm").metres == pytest.approx(0.015)
    assert _p("grasp_offset", "set", 1.5, "cm").metres == pytest.approx(0.015)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("set approach height to 12", "Give a unit"),
        ("increase approach height 2 cm", "'to' for a new value or 'by'"),
        ("set push depth to 4 mm", "no push_depth"),
        ("set approach height to -2 cm", "positive"),
        ("change approach height by 2 cm", "increase or decrease"),
        ("reset grasp offset", "Resetting one parameter"),
        ("raise and lower the lift by 2 cm", "both increase and decrease"),
        ("set approach height to 12 cm 13 cm", "one value"),
        ("", "empty"),
    ],
)
def test_edit_rejections(text: str, why: str) -> None:
    with pytest.raises(EditError, match=why) as info:
        parse_edits(text, STACK_PARAMS)
    assert not isinstance(info.value, EditNotUnderstood)


@pytest.mark.parametrize(
    "text",
    [
        "go a bit lower when grabbing",
        "make it better",
        "increase the height by 2 cm",
        "grip it a little deeper",
        "set approach height",
        "make it gentler on the approach",
        "lower the lift height a bit",
        "make the approach 2 cm gentler",
        # a value-less clause does not borrow the value of a clause with its own verb
        "raise the approach height and set the lift height to 5 cm",
        "make it gentler on the approach, set lift height to 5 cm",
        "make it gentler on the approach set lift height to 5 cm",
        # nor is it dropped beside a structural edit
        "raise the approach height and reset parameters",
        "remove step 3 and make the approach gentler",
    ],
)
def test_edit_not_understood(text: str) -> None:
    with pytest.raises(EditNotUnderstood):
        parse_edits(text, STACK_PARAMS)


def test_named_parameter_without_a_value_says_what_to_write() -> None:
    with pytest.raises(EditError, match="set approach height to 12 cm") as info:
        parse_edits("make it gentler on the approach", STACK_PARAMS)
    assert isinstance(info.value, EditNotUnderstood)
    assert "approach_height" in str(info.value)


def test_commas_separate_clauses() -> None:
    assert parse_edits("remove steps 9, 17", STACK_PARAMS) == [
        StepEdit(op="remove", step=9),
        StepEdit(op="remove", step=17),
    ]
    assert parse_edits("set approach height to 12 cm, remove step 3", STACK_PARAMS) == [
        _p("approach_height", "set", 12, "cm"),
        StepEdit(op="remove", step=3),
    ]
    assert parse_edits("raise both approach height and lift height by 2 cm", STACK_PARAMS) == [
        _p("approach_height", "increase", 2, "cm"),
        _p("lift_height", "increase", 2, "cm"),
    ]


def test_edit_non_text() -> None:
    with pytest.raises(EditError, match="must be text"):
        parse_edits(42, STACK_PARAMS)


def test_edit_models_validate() -> None:
    with pytest.raises(ValueError):
        ParameterEdit(parameter="grasp_offset", op="set", value=float("nan"))
    with pytest.raises(ValueError):
        ParameterEdit(parameter="grasp_offset", op="double", value=1.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        StepEdit(op="remove", step=0)


# ------------------------------------------------------------- bare numbers, plan's unit
def _lift_parameters() -> dict[str, object]:
    from hammr.templates import default_parameters

    return dict(default_parameters(Category.PICK_AND_LIFT))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # the plan shows grasp_offset as 0.015 m (1.5 cm), range 0.01-0.03 m: only m fits
        ("grasp offset 0.025", _p("grasp_offset", "set", 0.025, "m")),
        ("set grasp offset to 2", _p("grasp_offset", "set", 2, "cm")),
        ("set approach height to 12", _p("approach_height", "set", 12, "cm")),
        ("set approach height to 0.12", _p("approach_height", "set", 0.12, "m")),
        ("increase the lift height by 3", _p("lift_height", "increase", 3, "cm")),
    ],
)
def test_a_bare_number_is_read_in_the_unit_the_plan_shows(
    text: str, expected: ParameterEdit
) -> None:
    assert parse_edits(text, _lift_parameters()) == [expected]  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("increase approach height by 0.01", "both 0.01 m and 0.01 cm fit"),
        ("set lift height to 1", "in none of m, cm"),
    ],
)
def test_a_bare_number_that_fits_no_unit_or_two_is_refused_with_the_units(
    text: str, why: str
) -> None:
    with pytest.raises(EditError, match=why) as info:
        parse_edits(text, _lift_parameters())  # type: ignore[arg-type]
    assert "say the unit" in str(info.value)
    assert not isinstance(info.value, EditNotUnderstood)


def test_a_bare_number_in_millimetres_where_the_plan_shows_mm() -> None:
    from hammr.templates import default_parameters

    push = dict(default_parameters(Category.PUSH))
    assert parse_edits("push depth 4", push) == [_p("push_depth", "set", 4, "mm")]  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "unread"),
    [
        ("make it faster", None),
        ("make it faster and set the lift height to 5 cm", "make it faster"),
    ],
)
def test_an_unread_edit_is_named_once(text: str, unread: str | None) -> None:
    with pytest.raises(EditError) as caught:
        parse_edits(text, STACK_PARAMS)
    message = str(caught.value)
    if unread is None:  # the whole request: not "'make it faster' in 'make it faster'"
        assert message.count("make it faster") == 1 and "Could not read 'make it faster'" in message
    else:  # a part of a longer request: which part, in which request
        assert f"Could not read {unread!r} in {text!r}" in message
