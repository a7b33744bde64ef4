"""run() reports each stage and step as it starts and ends, in order, with measured results."""

from __future__ import annotations

import logging

import pytest

from hammr.approval import always_approve
from hammr.pipeline import run
from hammr.progress import EventKind, RunEvent, format_event
from hammr.sim import MujocoBackend

ORDERS = {
    # after approval the Motion agent looks again itself, as part of the motion stage
    (True, "check"): ("planning", "sensing", "perception", "approval", "motion"),
    (True, "full"): ("planning", "sensing", "perception", "approval", "motion"),
    (False, "check"): ("planning", "approval", "sensing", "perception", "motion"),
}


@pytest.mark.parametrize(("grounded", "relook"), list(ORDERS))
def test_stages_and_steps_are_reported_in_order(grounded: bool, relook: str) -> None:
    events: list[RunEvent] = []
    backend = MujocoBackend()
    try:
        result = run(
            "reach the red target",
            approve=always_approve,
            backend=backend,
            scorer=backend.scorer,
            seed=1,
            grounded=grounded,
            progress=events.append,
            relook=relook,
        )
    finally:
        backend.close()
    stages = [(e.kind, e.stage) for e in events if e.step is None]
    expected = []
    for stage in ORDERS[grounded, relook]:
        expected += [(EventKind.STAGE_STARTED, stage), (EventKind.STAGE_FINISHED, stage)]
    assert stages == expected
    steps = [(e.kind, e.step.index) for e in events if e.step is not None]
    indices = [s.index for s in result.plan.steps]
    assert steps == [
        pair
        for i in indices
        for pair in ((EventKind.STEP_STARTED, i), (EventKind.STEP_FINISHED, i))
    ]
    finished = [e.outcome for e in events if e.kind is EventKind.STEP_FINISHED]
    assert [o.detail for o in finished] == [o.detail for o in result.execution.outcomes]
    sensed = next(e for e in events if e.sensed is not None)
    assert sensed.stage == "sensing" and sensed.sensed.observations
    assert next(e for e in events if e.scene is not None).stage == "perception"
    elapsed = [e.elapsed for e in events]
    assert elapsed == sorted(elapsed)
    assert all(format_event(e) for e in events if e.step is not None)


def test_the_timeline_keeps_waiting_for_the_person_apart() -> None:
    def slow_person(plan):
        import time

        time.sleep(0.05)
        return always_approve(plan)

    backend = MujocoBackend()
    try:
        result = run("reach the red target", approve=slow_person, backend=backend, seed=1)
    finally:
        backend.close()
    assert result.waiting_time >= 0.05
    assert result.robot_work_time == sum(
        result.timings.get(k, 0.0) for k in ("sensing", "perception", "motion")
    )
    assert "waiting for approval" in result.summary()


def test_the_library_is_quiet_by_default(capsys) -> None:
    import hammr

    root = logging.getLogger("hammr")
    assert any(isinstance(h, logging.NullHandler) for h in root.handlers)
    assert hammr.__version__
    logging.getLogger("hammr.pipeline").warning("not shown")
    assert capsys.readouterr().err == ""
