"""run(): the whole chain, with the approval gate in front of every motion."""

from __future__ import annotations

import json

import pytest
from fake_backend import FakeBackend

from hammr.approval import Decision, always_approve
from hammr.audit import verify
from hammr.errors import ApprovalError
from hammr.pipeline import run


def test_rejected_plan_never_reaches_the_robot(tmp_path) -> None:
    backend = FakeBackend()
    with pytest.raises(ApprovalError):
        run(
            "pick up the red block and lift it up to the target",
            approve=lambda plan: Decision.reject("too risky", "operator"),
            backend=backend,
            audit=tmp_path / "log.jsonl",
        )
    assert backend.calls == []  # not even the task was loaded
    assert verify(tmp_path / "log.jsonl")


def test_perception_failure_stops_before_motion() -> None:
    backend = FakeBackend()  # its cameras see an empty black scene
    result = run("reach the red target", approve=always_approve, backend=backend)
    assert not result.success and result.execution is None and result.scene is None
    assert result.error
    assert backend.motions() == []


@pytest.mark.parametrize(
    ("command", "seed"),
    [("pick up the red block and lift it up to the target", 3), ("push the maroon button", 1)],
)
def test_simulated_episode_succeeds(command: str, seed: int, tmp_path) -> None:
    from hammr.sim import MujocoBackend

    log_path = tmp_path / "audit.jsonl"
    backend = MujocoBackend(width=320, height=240)
    result = run(command, approve=always_approve, backend=backend, seed=seed, audit=log_path)
    assert result.success, result.error
    assert result.execution is not None and result.execution.success
    assert result.task is not None and result.task.name == result.plan.task
    assert verify(log_path)
    events = [json.loads(line)["event"] for line in log_path.read_text().splitlines()]
    assert events[:2] == ["plan", "decision"]
    assert events.index("decision") < events.index("task_loaded") < events.index("action")
    assert events.count("action") == len(result.execution.outcomes)


def test_a_bad_variation_is_refused_before_anyone_is_asked() -> None:
    from hammr.errors import InvalidInputError
    from hammr.sim import MujocoBackend

    asked: list[object] = []

    def approver(plan):
        asked.append(plan)
        return always_approve(plan)

    with pytest.raises(InvalidInputError, match="from 0 to 19"):
        run(
            "pick up the red block and lift it up to the target",
            approve=approver,
            backend=MujocoBackend(width=64, height=48),
            variation=99,
        )
    assert asked == []
