"""The motion agent by composition: each step runs through its primitive, every primitive is a
small object handed its services, none moves without a live seal, and the task's kind is read in
one place."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest
from fake_backend import FakeBackend
from test_motion_agent import pick_scene

import hammr.agents.motion as motion_package
from hammr.agents import MotionAgent
from hammr.agents.motion.state import _Run
from hammr.approval import always_approve, request_approval
from hammr.errors import ApprovalError
from hammr.plan import Primitive, Step
from hammr.planner import Planner

PLANNER = Planner()
LIFT = "pick up the red block and lift it up to the target"
MOTION = Path(motion_package.__file__).parent
GRIPPER = (Primitive.OPEN_GRIPPER, Primitive.CLOSE_GRIPPER)


def _classes() -> list[tuple[str, type]]:
    """Every class defined in a module of hammr.agents.motion."""
    import importlib

    found = []
    for path in sorted(MOTION.glob("*.py")):
        module = importlib.import_module(f"hammr.agents.motion.{path.stem}")
        for name, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__ == module.__name__:
                found.append((f"{path.stem}.{name}", cls))
    return found


def test_no_class_of_the_motion_agent_inherits_from_another() -> None:
    inherited = [
        f"{name}({base.__name__})"
        for name, cls in _classes()
        for base in cls.__bases__
        if base.__module__.startswith("hammr.agents.motion")
    ]
    assert inherited == []
    assert MotionAgent.__bases__ == (object,)


def test_every_primitive_has_one_that_carries_it_out() -> None:
    steps = MotionAgent(FakeBackend())._steps
    assert set(steps.motions) | set(GRIPPER) == set(Primitive)
    assert not set(steps.motions) & set(GRIPPER)
    # each a distinct object of its own, handed its services (nothing shared by inheritance)
    assert len({id(p) for p in steps.motions.values()}) == len(steps.motions)


def _step(primitive: Primitive) -> Step:
    return Step(index=1, primitive=primitive, target="red cube", justification="By hand.")


@pytest.mark.parametrize("primitive", list(Primitive), ids=lambda p: p.value)
def test_a_primitive_called_directly_moves_nothing_without_a_live_seal(
    primitive: Primitive,
) -> None:
    backend = FakeBackend()
    steps = MotionAgent(backend)._steps
    run = _Run(plan=PLANNER.plan(LIFT), scene=pick_scene())  # built by hand: no approval
    step, goal = _step(primitive), np.array([0.5, -0.1, 0.2])
    with pytest.raises(ApprovalError):
        if primitive in GRIPPER:
            steps.gripper(run, step)
        else:
            steps.motions[primitive].carry_out(run, step, goal, None)
    assert backend.motions() == []


def test_a_step_runs_through_the_primitive_its_table_names() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    lift = agent._steps.motions[Primitive.LIFT]
    seen: list[tuple[str, int]] = []

    class Spy:
        def goal(self, run, step, here, values):  # type: ignore[no-untyped-def]
            seen.append(("goal", step.index))
            return lift.goal(run, step, here, values)

        def carry_out(self, run, step, goal, speed):  # type: ignore[no-untyped-def]
            seen.append(("carry_out", step.index))
            return lift.carry_out(run, step, goal, speed)

    agent._steps.motions[Primitive.LIFT] = Spy()
    plan = PLANNER.plan(LIFT)
    result = agent.execute(request_approval(plan, always_approve), pick_scene())
    index = next(s.index for s in plan.steps if s.primitive is Primitive.LIFT)
    assert result.success
    assert seen == [("goal", index), ("carry_out", index)]


def test_the_task_kind_is_read_from_the_plan_in_one_module() -> None:
    readers = sorted(
        path.name
        for path in MOTION.glob("*.py")
        if any(
            isinstance(node, ast.Name) and node.id == "Category"
            for node in ast.walk(ast.parse(path.read_text()))
        )
    )
    assert readers == ["kinds.py"]


@pytest.mark.parametrize(
    ("command", "flags"),
    [
        ("reach the red target", {}),
        ("push the maroon button", {"presses": True}),
        (LIFT, {"carries_to_centre": True}),
        ("stack 2 green blocks on the target", {"stacks": True}),
        ("put the red block on the green block", {}),
    ],
)
def test_the_kind_of_each_task(command: str, flags: dict[str, bool]) -> None:
    from hammr.agents.motion.kinds import TaskKind, kind_of

    assert kind_of(PLANNER.plan(command)) == TaskKind(**flags)


def test_a_category_given_by_name_is_the_same_kind() -> None:
    from hammr.agents.motion.kinds import TaskKind, kind_of

    plan = PLANNER.plan("stack 2 green blocks on the target")
    named = plan.model_copy(update={"category": "stack"})  # an open registry's category: a name
    assert named.category is not plan.category
    assert kind_of(named) == TaskKind(stacks=True)
