"""Templates (hammr.templates): parameters, steps, reasons, risk, dependencies."""

from __future__ import annotations

import pytest

from hammr.errors import EditError
from hammr.language import TaskSpec, parse_command
from hammr.plan import Category, Primitive, RiskLevel, Step
from hammr.tasks import registry
from hammr.templates import (
    assess_risk,
    build_steps,
    check_sequence,
    default_parameters,
)

P = Primitive

# The HAMMR reference system's parameter table: default, min, max.
REFERENCE = {
    Category.REACH: {"approach_height": (0.10, 0.05, 0.15)},
    Category.PICK_AND_LIFT: {
        "approach_height": (0.15, 0.10, 0.20),
        "grasp_offset": (0.015, 0.01, 0.03),
    },
    Category.PUSH: {"approach_height": (0.10, 0.05, 0.15), "push_depth": (0.003, 0.001, 0.005)},
    Category.PICK_AND_PLACE: {
        "approach_height": (0.15, 0.10, 0.20),
        "grasp_offset": (0.015, 0.01, 0.03),
        "drop_height": (0.10, 0.05, 0.15),
    },
    Category.STACK: {"approach_height": (0.15, 0.10, 0.20), "grasp_offset": (0.01, 0.01, 0.03)},
    # not in the reference table: as its stacking, one block
    Category.PLACE_ON: {"approach_height": (0.15, 0.10, 0.20), "grasp_offset": (0.015, 0.01, 0.03)},
    # not in the reference table: as its reach, the tool comes down onto the table
    Category("slide"): {"approach_height": (0.10, 0.05, 0.15)},
}

COMMANDS = {
    Category.REACH: "reach the red target",
    Category.PUSH: "push the maroon button",
    Category.PICK_AND_LIFT: "pick up the red block and lift it up to the target",
    Category.PICK_AND_PLACE: "put rubbish in bin",
    Category.STACK: "stack 3 green blocks",
    Category.PLACE_ON: "put the red block on the green block",
    Category("slide"): "push the red block to the green target",
}


@pytest.mark.parametrize("category", list(Category))
def test_ranges_cover_the_reference_table(category: Category) -> None:
    params = default_parameters(category)
    for name, (default, lo, hi) in REFERENCE[category].items():
        p = params[name]
        assert p.min <= lo and p.max >= hi, name
        assert p.min <= default <= p.max, name


def test_reference_defaults_kept_where_they_work() -> None:
    assert default_parameters(Category.PICK_AND_LIFT)["grasp_offset"].value == 0.015
    assert default_parameters(Category.STACK)["approach_height"].value == 0.15
    # the press goes beyond the task's 3 mm success threshold, inside the 7 mm travel
    push = default_parameters(Category.PUSH)["push_depth"]
    assert 0.003 < push.value <= push.max <= 0.007


def test_every_category_has_its_parameters() -> None:
    assert {task.category for task in registry.all_tasks() if task.parameters} == set(Category)
    assert set(default_parameters(Category.STACK)) == {
        "approach_height",
        "grasp_offset",
        "lift_height",
        "drop_height",
        "stack_clearance",
    }


def _steps(category: Category) -> tuple[TaskSpec, tuple[Step, ...]]:
    spec = parse_command(COMMANDS[category])
    return spec, build_steps(spec, default_parameters(category))


@pytest.mark.parametrize(
    ("category", "primitives"),
    [
        (Category.REACH, [P.APPROACH_ABOVE, P.MOVE_TO]),
        (Category.PUSH, [P.CLOSE_GRIPPER, P.APPROACH_ABOVE, P.PRESS, P.RETRACT]),
        (
            Category.PICK_AND_LIFT,
            [
                P.OPEN_GRIPPER,
                P.APPROACH_ABOVE,
                P.DESCEND_TO_GRASP,
                P.CLOSE_GRIPPER,
                P.LIFT,
                P.TRANSPORT_TO,
            ],
        ),
        (
            Category.PICK_AND_PLACE,
            [
                P.OPEN_GRIPPER,
                P.APPROACH_ABOVE,
                P.DESCEND_TO_GRASP,
                P.CLOSE_GRIPPER,
                P.LIFT,
                P.TRANSPORT_TO,
                P.PLACE,
                P.OPEN_GRIPPER,
                P.RETRACT,
            ],
        ),
    ],
)
def test_step_sequences(category: Category, primitives: list[Primitive]) -> None:
    spec, steps = _steps(category)
    assert [s.primitive for s in steps] == primitives
    assert [s.index for s in steps] == list(range(1, len(steps) + 1))
    check_sequence(spec, steps)


def test_stack_repeats_the_cycle_with_growing_levels() -> None:
    spec, steps = _steps(Category.STACK)
    assert len(steps) == 1 + 8 * 3
    # every step of cycle k carries k - 1: the executor picks the k-th block by it
    assert [s.stack_level for s in steps] == [0] * 9 + [1] * 8 + [2] * 8
    assert sum(s.primitive is P.CLOSE_GRIPPER for s in steps) == 3
    places = [s for s in steps if s.primitive is P.PLACE]
    assert [s.stack_level for s in places] == [0, 1, 2]
    assert places[0].parameters == ("drop_height",)
    assert places[1].parameters == ("drop_height", "stack_clearance")
    # the height of the blocks below is measured, not a parameter: the plan says so
    assert all("measured" in p.justification for p in places[1:])
    assert default_parameters(Category.STACK)["stack_clearance"].value == 0.0
    transports = [s for s in steps if s.primitive is P.TRANSPORT_TO]
    assert [s.stack_level for s in transports] == [0, 1, 2]
    assert all(s.target == "target plane" for s in places + transports)
    assert "block 2 of 3" in steps[9].justification
    check_sequence(spec, steps)


@pytest.mark.parametrize("category", list(Category))
def test_every_justification_names_its_parameters_and_values(category: Category) -> None:
    _, steps = _steps(category)
    params = default_parameters(category)
    for step in steps:
        assert len(step.justification) > 30
        for name in step.parameters:
            assert name in step.justification, (step.index, name)
        if step.parameters:
            assert any(ch.isdigit() for ch in step.justification)
    assert {n for s in steps for n in s.parameters} <= set(params)


@pytest.mark.parametrize("category", list(Category))
def test_gripper_state_tracks_the_gripper(category: Category) -> None:
    _, steps = _steps(category)
    state = None
    for step in steps:
        if step.primitive is P.OPEN_GRIPPER:
            state = "open"
        elif step.primitive is P.CLOSE_GRIPPER:
            state = "closed"
        assert step.gripper_after == state


def test_risk_comes_from_structure() -> None:
    assert assess_risk(parse_command(COMMANDS[Category.REACH]))[0] is RiskLevel.LOW
    assert assess_risk(parse_command(COMMANDS[Category.PUSH]))[0] is RiskLevel.LOW
    assert assess_risk(parse_command(COMMANDS[Category.PICK_AND_LIFT]))[0] is RiskLevel.MEDIUM
    assert assess_risk(parse_command(COMMANDS[Category.PICK_AND_PLACE]))[0] is RiskLevel.MEDIUM
    level, reason = assess_risk(parse_command("stack 2 red blocks"))
    assert level is RiskLevel.HIGH and "2 blocks" in reason


@pytest.mark.parametrize(
    ("category", "drop", "why"),
    [
        (Category.PICK_AND_LIFT, P.CLOSE_GRIPPER, "LIFT needs a grasped object"),
        (Category.PICK_AND_LIFT, P.OPEN_GRIPPER, "gripper opened first"),
        (Category.PICK_AND_LIFT, P.APPROACH_ABOVE, "APPROACH_ABOVE"),
        (Category.PICK_AND_LIFT, P.LIFT, "sideways"),
        (Category.PICK_AND_LIFT, P.TRANSPORT_TO, "end holding"),
        (Category.PICK_AND_PLACE, P.PLACE, "away from the bin"),
        (Category.PUSH, P.PRESS, "must PRESS"),
        (Category.PUSH, P.APPROACH_ABOVE, "APPROACH_ABOVE"),
        (Category.REACH, P.MOVE_TO, "MOVE_TO"),
    ],
)
def test_dependencies(category: Category, drop: Primitive, why: str) -> None:
    spec, steps = _steps(category)
    first = next(i for i, s in enumerate(steps) if s.primitive is drop)
    with pytest.raises(EditError, match=why):
        check_sequence(spec, steps[:first] + steps[first + 1 :])


def test_stack_dependencies() -> None:
    spec, steps = _steps(Category.STACK)
    mid_retract = steps[8]
    assert mid_retract.primitive is P.RETRACT
    with pytest.raises(EditError, match="sideways"):
        check_sequence(spec, steps[:8] + steps[9:])
    check_sequence(spec, steps[:-1])  # the final retract may go
    with pytest.raises(EditError, match="place 3 blocks"):
        check_sequence(spec, steps[:17])
