"""A task says in data how it is described and what perception is asked to find.

The built-in tasks declare ``description`` and ``perceived`` as templates; what they render is
what their methods returned before (the plan's rendering and the perception benchmark read
them). A task that neither declares them nor overrides ``describe`` or ``asks`` is refused when
it is registered, naming the attribute to set, not when a plan is first shown.
"""

from __future__ import annotations

import pytest

from hammr.errors import InvalidInputError
from hammr.plan import Category, RiskLevel
from hammr.planner import Planner
from hammr.tasks import PlanningTask, registry

DESCRIBED = {
    "reach the red target": "move the tool to the red sphere",
    "push the maroon button": "press the maroon button",
    "press the button to turn on the green light": "press the button",
    "pick up the red block and lift it up to the target": (
        "pick up the red cube and lift it into the lift target"
    ),
    "put rubbish in bin": "pick up the rubbish and put it in the bin",
    "stack 3 green blocks": "stack 3 x green cube on the target plane",
    "put the red block on the green block": "pick up the red cube and put it on the green cube",
}

ASKED = {
    "reach_target": ((("navy sphere", "target"),), ((" sphere", "target"),)),
    "push_button": ((("navy button", "button"),), ((" button", "button"),)),
    "pick_and_lift": (
        (("navy cube", "target"), ("lift target", "zone")),
        ((" cube", "target"), ("lift target", "zone")),
    ),
    "put_rubbish_in_bin": (
        (("rubbish", "rubbish"), ("bin", "bin")),
        (("rubbish", "rubbish"), ("bin", "bin")),
    ),
    "stack_blocks": (
        (("navy cube", "target"), ("target plane", "plane")),
        ((" cube", "target"), ("target plane", "plane")),
    ),
    "place_on": (
        (("navy cube", "object"), ("green cube", "destination")),
        ((" cube", "object"), ("", "destination")),
    ),
}
"""Per task: the asks for ``{"color": "navy", "destination": "green cube"}``, and for ``{}``."""


@pytest.mark.parametrize("command", sorted(DESCRIBED))
def test_a_built_in_plan_is_described_as_before(command: str) -> None:
    plan = Planner().plan(command)
    assert registry.get(plan.task).describe(plan) == DESCRIBED[command]


@pytest.mark.parametrize("name", sorted(ASKED))
def test_a_built_in_task_asks_perception_as_before(name: str) -> None:
    task = registry.get(name)
    full, empty = ASKED[name]
    assert task.asks({"color": "navy", "destination": "green cube"}) == full
    assert task.asks({}) == empty  # an absent parameter reads as empty


class _Silent(PlanningTask):
    """A task that says nothing of how it is described or what perception must find."""

    name = "silent_task"
    category = Category("silent")
    summary = "a task that declares too little"

    def claims(self, w):
        return False

    def read(self, w):
        raise AssertionError("never claimed")

    def steps(self, spec):
        return []

    def reason(self, spec, step, parameters, holding):
        return "-"

    def risk(self, spec):
        return RiskLevel.LOW, "nothing moves"

    def goal_problem(self, spec, state):
        return None


class _Described(_Silent):
    name = "described_task"
    category = Category("described")
    description = "keep still near the {object}"


def test_a_task_that_declares_neither_is_refused_at_registration() -> None:
    before = [t.name for t in registry.all_tasks()]
    with pytest.raises(InvalidInputError, match="declares no description; set the class"):
        registry.register(_Silent())
    with pytest.raises(InvalidInputError, match="declares no perceived; set the class"):
        registry.register(_Described())
    assert [t.name for t in registry.all_tasks()] == before  # nothing was registered
