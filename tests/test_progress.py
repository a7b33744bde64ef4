"""run() reports each stage and step as it starts and ends, in order, with measured results."""

from __future__ import annotations

import logging

import pytest

from hammr.approval import always_approve
from hammr.pipeline import run
from hammr.progress import EventKind, RunEvent, format_event
from hammr.sim import MujocoBackend

S, F = EventKind.STAGE_STARTED, EventKind.STAGE_FINISHED
LOOK = [(S, "motion"), (S, "look"), (F, "look"), (F, "motion")]  # the agent's look, in motion
ORDERS = {
    True: [(k, s) for s in ("planning", "sensing", "perception", "approval") for k in (S, F)]
    + LOOK,
    # approved first; then the task is loaded, and the agent's look is the one look
    False: [(k, s) for s in ("planning", "approval", "sensing") for k in (S, F)] + LOOK,
}


@pytest.mark.parametrize("grounded", [True, False])
def test_stages_and_steps_are_reported_in_order(grounded: bool) -> None:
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
        )
    finally:
        backend.close()
    assert result.success, result.error
    stages = [(e.kind, e.stage) for e in events if e.step is None]
    assert stages == ORDERS[grounded]
    steps = [(e.kind, e.step.index) for e in events if e.step is not None]
    indices = [s.index for s in result.plan.steps]
    assert steps == [
        pair
        for i in indices
        for pair in ((EventKind.STEP_STARTED, i), (EventKind.STEP_FINISHED, i))
    ]
    first_step = next(i for i, e in enumerate(events) if e.step is not None)
    looked = next(i for i, e in enumerate(events) if e.stage == "look" and e.kind is F)
    assert looked < first_step  # the agent looks before its first motion
    finished = [e.outcome for e in events if e.kind is EventKind.STEP_FINISHED]
    assert [o.detail for o in finished] == [o.detail for o in result.execution.outcomes]
    sensed = [e.stage for e in events if e.sensed is not None]
    scenes = [e.stage for e in events if e.scene is not None]
    # every capture and every perception is reported with its frames and objects
    assert sensed == (["sensing", "look"] if grounded else ["look"])
    assert scenes == (["perception", "look"] if grounded else ["look"])
    look = events[looked]
    assert look.sensed.observations and look.scene is result.execution.scene
    assert look.seconds is not None and look.detail == ""
    elapsed = [e.elapsed for e in events]
    assert elapsed == sorted(elapsed)
    assert all(format_event(e) for e in events if e.step is not None)
    assert format_event(look) == f"  look done in {look.seconds:.2f} s"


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
