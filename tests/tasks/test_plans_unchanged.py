"""Plans do not change when the tasks move: a corpus of commands plans to the sealed digests.

A plan's digest is sealed at approval and journalled, so the plan a command comes to (its JSON,
and so its digest) must stay byte-identical however the task registry is arranged. The fixture
``plan_digests.json`` holds the digest of every plan of the corpus (commands of all six
built-in tasks, and edits of one plan of each), taken before the tasks became modules.
Regenerate it only for a change that means to change plans: ``python
tests/tasks/test_plans_unchanged.py``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from hammr.planner import Planner

FIXTURE = Path(__file__).with_name("plan_digests.json")

EDITS = (
    "set approach height to 12 cm",
    "raise the lift height by 2 cm",
    "reset parameters",
    "remove step 1",
)
"""Edit requests applied to the first command of each task ("||" joins command and edit)."""


def _digests() -> dict[str, str]:
    sys.path.insert(0, str(Path(__file__).parents[1] / "language"))
    from phrasings import HANDLED

    planner = Planner()
    out: dict[str, str] = {}
    firsts: dict[str, str] = {}
    for command, *_ in HANDLED:
        plan = planner.plan(command)
        out[command] = plan.digest
        firsts.setdefault(plan.task, command)
    for command in firsts.values():
        plan = planner.plan(command)
        for request in EDITS:
            try:
                out[f"{command} || {request}"] = planner.edit(plan, request).digest
            except Exception as exc:  # an edit a task refuses must stay refused, same type
                out[f"{command} || {request}"] = f"refused: {type(exc).__name__}"
    return out


def test_the_fixture_covers_every_built_in_task() -> None:
    fixture = json.loads(FIXTURE.read_text())
    assert len(fixture) >= 60
    planner = Planner()
    tasks = {planner.plan(c).task for c in fixture if " || " not in c}
    assert tasks == {
        "reach_target",
        "push_button",
        "pick_and_lift",
        "put_rubbish_in_bin",
        "stack_blocks",
        "place_on",
    }


@pytest.mark.parametrize("part", ["plans", "edits"])
def test_every_plan_of_the_corpus_has_its_sealed_digest(part: str) -> None:
    fixture = json.loads(FIXTURE.read_text())
    current = _digests()
    keys = sorted(k for k in fixture if (" || " in k) == (part == "edits"))
    assert keys
    changed = [k for k in keys if current.get(k) != fixture[k]]
    assert not changed, f"{len(changed)} plans changed, e.g. {changed[:3]}"


if __name__ == "__main__":  # regenerate the fixture
    FIXTURE.write_text(json.dumps(_digests(), indent=1, sort_keys=True) + "\n")
