"""Every instruction the simulated tasks give is read by the rule-based Planner as that task.

The task, the colour of the object acted on (for push_button, the button's) and, for
stack_blocks, the number of blocks must all come out of the words, for every variation.
"""

from __future__ import annotations

import pytest

from hammr.planner import Planner
from hammr.sim.tasks import TASKS


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner()


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_phrasing_of_every_variation_is_planned_as_its_task(
    planner: Planner, name: str
) -> None:
    task = TASKS[name]
    assert task.num_variations >= 1
    failures: list[str] = []
    phrasings = 0
    for variation in range(task.num_variations):
        parameters = task.parameters(variation)
        descriptions = task.descriptions(variation)
        assert descriptions, f"{name} variation {variation} has no descriptions"
        for text in descriptions:
            phrasings += 1
            try:
                plan = planner.plan(text)
            except Exception as exc:  # collect every failure, then report them together
                failures.append(f"v{variation} {text!r}: {type(exc).__name__}: {exc}")
                continue
            got: dict[str, object] = {"task": plan.task, "color": plan.color}
            want: dict[str, object] = {"task": task.name, "color": parameters.get("color")}
            if name == "stack_blocks":
                got["count"] = plan.count
                want["count"] = parameters["num_blocks"]
            if "destination" in parameters:
                got["destination"] = plan.destination
                want["destination"] = parameters["destination"]
            if got != want:
                failures.append(f"v{variation} {text!r}: read as {got}, expected {want}")
    assert phrasings >= task.num_variations
    assert not failures, f"{len(failures)} of {phrasings} phrasings failed:\n" + "\n".join(failures)


def test_colour_is_checked_where_the_task_has_one() -> None:
    # The comparison above would pass trivially if no task had a colour parameter.
    coloured = [n for n, t in TASKS.items() if "color" in t.parameters(0)]
    assert {"reach_target", "push_button", "pick_and_lift", "stack_blocks"} <= set(coloured)
    assert "num_blocks" in TASKS["stack_blocks"].parameters(0)
