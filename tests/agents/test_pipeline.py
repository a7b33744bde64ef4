"""run(): the whole chain, with the approval gate in front of every motion."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path

import numpy as np
import pytest
from fake_backend import FakeBackend, FakeScorer

from hammr.agents import SceneEstimate
from hammr.approval import Decision, always_approve
from hammr.audit import verify
from hammr.errors import ApprovalError, InvalidInputError, VariationError
from hammr.perception.ground import Object3D
from hammr.pipeline import EpisodeResult, run


def test_rejected_plan_never_reaches_the_robot_in_the_ungrounded_order(tmp_path) -> None:
    backend = FakeBackend()
    with pytest.raises(ApprovalError):
        run(
            "pick up the red block and lift it up to the target",
            approve=lambda plan: Decision.reject("too risky", "operator"),
            backend=backend,
            audit=tmp_path / "log.jsonl",
            grounded=False,
        )
    assert backend.calls == []  # not even the task was loaded
    assert verify(tmp_path / "log.jsonl")


def test_perception_failure_stops_before_motion() -> None:
    backend = FakeBackend()  # its cameras see an empty black scene
    asked: list[object] = []
    result = run("reach the red target", approve=asked.append, backend=backend)  # type: ignore[arg-type]
    assert not result.success and result.execution is None and result.scene is None
    assert not result.executed and result.solved is None  # no scorer was given
    assert result.error and result.approved is None and asked == []  # grounded: never asked
    assert backend.motions() == []
    result = run("reach the red target", approve=always_approve, backend=backend, grounded=False)
    assert result.approved is not None and result.scene is None and backend.motions() == []


@pytest.mark.parametrize(
    ("command", "seed"),
    [("pick up the red block and lift it up to the target", 3), ("push the maroon button", 1)],
)
def test_simulated_episode_succeeds(command: str, seed: int, tmp_path) -> None:
    from hammr.sim import MujocoBackend

    log_path = tmp_path / "audit.jsonl"
    backend = MujocoBackend(width=320, height=240)
    result = run(
        command,
        approve=always_approve,
        backend=backend,
        scorer=backend.scorer,
        seed=seed,
        audit=log_path,
    )
    assert result.success, result.error
    assert result.executed and result.solved and result.solved_at is not None
    assert result.execution is not None and result.execution.success
    assert result.task is not None and result.task.name == result.plan.task
    assert verify(log_path)
    events = [json.loads(line)["event"] for line in log_path.read_text().splitlines()]
    # the grounded order: look (moving nothing), then ask, then move
    assert events[:4] == ["task_loaded", "perceived", "plan", "decision"]
    assert events.index("decision") < events.index("execution_started") < events.index("action")
    assert events.count("action") == len(result.execution.outcomes)


def test_a_bad_variation_is_refused_before_anyone_is_asked() -> None:
    from hammr.sim import MujocoBackend

    asked: list[object] = []

    def approver(plan):
        asked.append(plan)
        return always_approve(plan)

    with pytest.raises(VariationError, match="from 0 to 19"):
        run(
            "pick up the red block and lift it up to the target",
            approve=approver,
            backend=MujocoBackend(width=64, height=48),
            variation=99,
        )
    assert asked == []


class _Perceived:
    """Stands in for perception: one red cube and the lift target, wherever asked."""

    def __init__(self) -> None:
        cube = Object3D(
            "red cube",
            np.array([0.5, -0.1, 0.025]),
            0.05,
            0.3,
            np.full(3, 0.05),
            0.9,
            "red",
            ("front",),
            "cube",
        )
        zone = Object3D(
            "lift target",
            np.array([0.45, 0.1, 0.25]),
            0.29,
            None,
            np.full(3, 0.08),
            0.9,
            None,
            ("front",),
            "zone",
        )
        self.scene = SceneEstimate({"red cube": (cube,), "lift target": (zone,)})

    def __call__(self, observations, plan) -> SceneEstimate:
        return self.scene


@pytest.fixture
def perceived(monkeypatch):
    fake = _Perceived()
    monkeypatch.setattr(
        "hammr.pipeline.PerceptionAgent.perceive", lambda self, obs, plan, **_: fake(obs, plan)
    )
    return fake


PICK = "pick up the red block and lift it up to the target"


def test_a_task_solved_for_a_moment_counts(perceived) -> None:
    scorer = FakeScorer(solved_after=3)  # solved after the third action only, then not again
    result = run(PICK, approve=always_approve, backend=FakeBackend(), scorer=scorer)
    assert result.executed and result.solved is True and result.success
    assert result.solved_at == 3  # OPEN (1), APPROACH (2), DESCEND (3): the third action
    assert scorer.calls == 3  # once solved, it is not asked again


def test_executed_but_not_solved_is_no_success(perceived) -> None:
    scorer, backend = FakeScorer(), FakeBackend()
    result = run(PICK, approve=always_approve, backend=backend, scorer=scorer)
    assert result.executed and result.solved is False and not result.success
    assert scorer.calls == len(backend.motions()) + 1  # after every action, and at the end
    assert result.error is None and "solved: no" in result.summary()


def test_without_a_scorer_success_means_executed(perceived) -> None:
    result = run(PICK, approve=always_approve, backend=FakeBackend())
    assert result.executed and result.solved is None and result.success


def test_a_failed_step_is_no_success_even_when_solved(perceived) -> None:
    scorer = FakeScorer(solved_after=1, stays=True)
    result = run(PICK, approve=always_approve, backend=FakeBackend(fail_move=3), scorer=scorer)
    assert result.solved is True and not result.executed and not result.success
    assert result.error and "blocked" in result.error


def test_an_episode_result_never_says_success_with_an_error(perceived) -> None:
    result = run(PICK, approve=always_approve, backend=FakeBackend())
    with pytest.raises(InvalidInputError):
        EpisodeResult(
            result.command,
            result.plan,
            result.approved,
            None,
            result.scene,
            result.execution,
            True,
            True,
            "a step failed",
        )
    with pytest.raises(InvalidInputError):  # not executed, and no reason given
        EpisodeResult(result.command, result.plan, result.approved, None, None, None, False, None)


def test_variations_come_from_the_backend(perceived) -> None:
    variations = ({"color": "green"}, {"color": "red"})
    backend = FakeBackend(variations=variations)
    run(PICK, approve=always_approve, backend=backend)
    assert backend.calls[0] == ("load_task", ("pick_and_lift", 1))  # the red one
    asked: list[object] = []

    def approver(plan):
        asked.append(plan)
        return always_approve(plan)

    with pytest.raises(VariationError, match="no variation with"):
        run(
            "pick up the blue block and lift it up to the target",
            approve=approver,
            backend=FakeBackend(variations=variations),
        )
    with pytest.raises(VariationError, match="from 0 to 1"):
        run(PICK, approve=approver, backend=FakeBackend(variations=variations), variation=2)
    assert asked == []


def test_a_rejection_in_the_grounded_order_moves_nothing(perceived, tmp_path) -> None:
    backend = FakeBackend()
    shown = []

    class Person:
        def __call__(self, plan):  # type: ignore[no-untyped-def]
            raise AssertionError("the grounded view must be used")

        def review_grounded(self, plan, grounded):  # type: ignore[no-untyped-def]
            shown.append(grounded)
            return Decision.reject("the block is too close to the edge", "ann")

    with pytest.raises(ApprovalError, match="rejected"):
        run(PICK, approve=Person(), backend=backend, audit=tmp_path / "log.jsonl")
    (grounded,) = shown
    assert grounded.image is not None and grounded.image.png.startswith(b"\x89PNG")
    assert {o.key for o in grounded.objects} == {"red cube#1", "lift target#1"}
    assert backend.motions() == [] and backend.calls[0][0] == "load_task"
    records = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    plan_record = next(r for r in records if r["event"] == "plan")
    assert plan_record["data"]["grounded"]["digest"] == grounded.digest


class _Unfinished:
    """An approver whose answers are no valid decision, or who fails while deciding."""

    def __init__(self, answer: str) -> None:
        self.answer = answer

    def __call__(self, plan):  # type: ignore[no-untyped-def]
        return self.review_grounded(plan, None)

    def review_grounded(self, plan, grounded):  # type: ignore[no-untyped-def]
        if self.answer == "raise":
            raise ConnectionError("the approval screen went away")
        if self.answer == "no approver":
            return Decision.model_construct(kind="approve")
        return Decision.model_construct(kind="approve", approver="   ")


@pytest.mark.parametrize("grounded", [True, False])
@pytest.mark.parametrize(
    ("answer", "said"),
    [
        ("no approver", "approver returned an invalid decision"),
        ("blank approver", "approver returned an invalid decision"),
        ("raise", "The approver failed: ConnectionError: the approval screen went away"),
    ],
)
def test_an_invalid_decision_is_reported_as_one_and_moves_nothing(
    perceived, tmp_path, grounded: bool, answer: str, said: str
) -> None:
    backend = FakeBackend()
    with pytest.raises(ApprovalError, match=said) as err:
        run(
            PICK,
            approve=_Unfinished(answer),
            backend=backend,
            audit=tmp_path / "log.jsonl",
            grounded=grounded,
        )
    assert "robot backend failed" not in str(err.value)
    assert backend.motions() == []
    records = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    (decision,) = [r["data"] for r in records if r["event"] == "decision"]
    assert decision["kind"] == "invalid" and decision["error"] == str(err.value)
    assert verify(tmp_path / "log.jsonl")


def test_the_seal_covers_the_grounding_and_motion_follows_it(perceived) -> None:
    backend = FakeBackend()
    result = run(PICK, approve=always_approve, backend=backend)
    assert result.success and result.approved is not None
    grounded = result.approved.grounded
    assert grounded is not None and result.approved.grounded_digest == grounded.digest
    moves = [c[1][0] for c in backend.calls if c[0] == "move"]
    assert moves[0] == pytest.approx(grounded.steps[1].tool_goal, abs=1e-4)


def test_a_backend_that_is_not_one_is_refused_before_anyone_is_asked() -> None:
    asked: list[object] = []
    with pytest.raises(InvalidInputError, match="not a robot backend"):
        run("reach the red target", approve=asked.append, backend=object())  # type: ignore[arg-type]
    assert asked == []


class _Broken(FakeBackend):
    def get_camera_observation(self, camera: str = "front"):  # type: ignore[no-untyped-def]
        raise RuntimeError("camera unplugged")


@pytest.mark.parametrize("grounded", [True, False])
def test_a_backend_fault_while_looking_is_a_failed_episode(tmp_path, grounded: bool) -> None:
    backend = _Broken()
    log = tmp_path / "log.jsonl"
    result = run(
        "reach the red target",
        approve=always_approve,
        backend=backend,
        audit=log,
        grounded=grounded,
    )
    assert not result.success and "RuntimeError: camera unplugged" in (result.error or "")
    assert backend.stopped.is_set() and backend.motions() == []
    records = [json.loads(line) for line in log.read_text().splitlines()]
    halted = [r for r in records if r["event"] == "execution_halted"]
    assert halted and halted[0]["data"]["cause"] == "fault"
    assert verify(log)


class _Exploding(FakeBackend):
    def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
        if self.moves == 1:
            raise TimeoutError("no reply from the controller")
        return super().move_to_position(position, **kw)


def test_a_backend_fault_during_motion_is_a_failed_episode(perceived, tmp_path) -> None:
    backend = _Exploding()
    result = run(PICK, approve=always_approve, backend=backend, audit=tmp_path / "log.jsonl")
    assert not result.success and not result.executed and backend.stopped.is_set()
    assert result.execution is not None and result.execution.halted_by == "fault"
    assert "TimeoutError" in (result.error or "")


def test_a_cancel_token_interrupts_and_is_recorded(perceived, tmp_path) -> None:
    import threading

    cancel = threading.Event()

    class Cancelling(FakeBackend):
        def move_to_position(self, position, **kw):  # type: ignore[no-untyped-def]
            cancel.set()
            return super().move_to_position(position, **kw)

    backend = Cancelling()
    log = tmp_path / "log.jsonl"
    result = run(PICK, approve=always_approve, backend=backend, audit=log, cancel=cancel)
    assert result.interrupted and not result.success and backend.stopped.is_set()
    assert backend.moves == 1
    events = [json.loads(line)["event"] for line in log.read_text().splitlines()]
    assert "interrupted" in events and events[-1] == "episode"


class _NoState(FakeBackend):
    def get_state(self):  # type: ignore[no-untyped-def]
        return None


def test_a_malformed_state_while_grounding_is_a_failed_episode(perceived, tmp_path) -> None:
    asked: list[object] = []
    backend = _NoState()
    result = run(PICK, approve=asked.append, backend=backend)  # type: ignore[arg-type]
    assert not result.success and "get_state returned NoneType" in (result.error or "")
    assert asked == [] and backend.stopped.is_set() and backend.motions() == []


def test_after_a_fault_recovery_is_offered_and_runs_only_when_approved(perceived) -> None:
    from hammr.agents import MotionAgent
    from hammr.approval import RecoveryPlan, approve_recovery

    backend = _Exploding()  # the second move raises, the first one moved the arm
    backend.moves = 0
    result = run(PICK, approve=always_approve, backend=backend)
    assert not result.success and result.recovery is not None
    recovery = result.recovery
    assert recovery.start == pytest.approx(tuple(backend.position))
    moved_before = len(backend.motions())
    # forged waypoints are refused; a rejection moves nothing
    data = recovery.model_dump(mode="json")
    data.update(waypoints=[[0.9, 0.9, 0.0]], digest="")
    with pytest.raises(Exception, match="waypoints"):
        RecoveryPlan.model_validate(data)
    with pytest.raises(ApprovalError, match="did not approve"):
        approve_recovery(recovery, lambda r: Decision.reject("not yet", "ann"))
    with pytest.raises(ApprovalError):
        MotionAgent(backend).recover(recovery)  # type: ignore[arg-type]
    assert len(backend.motions()) == moved_before

    shown: list[str] = []

    def person(r):  # type: ignore[no-untyped-def]
        shown.append(r.to_text())
        return Decision.approve("ann")

    approved = approve_recovery(recovery, person)
    assert "RECOVERY" in shown[0] and "open the gripper" in shown[0]
    backend.moves = 10  # past the fault
    done = MotionAgent(backend).recover(approved)
    assert done.success, done.error
    assert tuple(backend.position) == pytest.approx(recovery.waypoints[-1])
    assert backend.calls[-1] == ("gripper", "open")


def test_agents_get_the_protocol_only_never_the_simulators_evaluation_interface(
    monkeypatch,
) -> None:
    # A simulator's ground truth and scorer stay with the caller: whatever backend object is
    # passed, the agents receive a view with the protocol's members and nothing else.
    import hammr.pipeline as pipeline

    seen: list[object] = []
    real = pipeline.SensingAgent

    def spy(robot, cameras=None):
        seen.append(robot)
        return real(robot, cameras)

    monkeypatch.setattr(pipeline, "SensingAgent", spy)
    backend = FakeBackend()
    backend.ground_truth = lambda: "the answer"  # type: ignore[attr-defined]
    run("reach the red target", approve=always_approve, backend=backend, scorer=FakeScorer())
    (robot,) = seen
    assert robot is not backend
    for name in ("ground_truth", "task_success", "calls"):
        assert not hasattr(robot, name)
    assert robot.cameras() == backend.cameras()  # the protocol is forwarded unchanged


def _cut_two(log: Path) -> None:
    log.write_bytes(b"".join(log.read_bytes().splitlines(keepends=True)[:-2]))


def _log_a_directory(log: Path) -> None:
    log.unlink()
    log.mkdir()


def _head_a_fifo(log: Path) -> None:
    head = log.with_name(log.name + ".head")
    head.unlink()
    os.mkfifo(head)


def _junk_appended(log: Path) -> None:
    with log.open("ab") as f:
        f.write(b"junk\n")


@pytest.mark.parametrize(
    "tamper",
    [_cut_two, _log_a_directory, _head_a_fifo, _junk_appended],
    ids=lambda t: t.__name__.strip("_"),
)
def test_an_audit_log_tampered_with_mid_run_is_a_recorded_halt_never_a_traceback(
    perceived, tmp_path: Path, tamper
) -> None:
    log = tmp_path / "log.jsonl"
    seen: list[int] = []

    class Tampered(FakeBackend):
        def move_to_position(self, position, *, yaw=None, speed=None, approach=None):  # type: ignore[no-untyped-def]
            result = super().move_to_position(position, yaw=yaw, speed=speed, approach=approach)
            if not seen:
                tamper(log)
                seen.append(len(self.motions()))
            return result

    backend = Tampered()
    done: list[object] = []
    episode = threading.Thread(
        target=lambda: done.append(run(PICK, approve=always_approve, backend=backend, audit=log)),
        daemon=True,
    )
    episode.start()
    episode.join(60)  # a generous wait: a log that blocks its writer never ends the episode
    if not done:  # let a writer blocked on a named pipe go, then fail
        for fifo in (log, log.with_name(log.name + ".head")):
            if fifo.is_fifo():
                os.close(os.open(fifo, os.O_RDWR | os.O_NONBLOCK))
        episode.join(60)
    assert done and isinstance(done[0], EpisodeResult), f"run() did not return: {done!r}"
    result = done[0]
    assert seen, "the episode never moved"
    assert not result.executed and not result.success
    assert "audit log" in (result.error or "") and str(log) in (result.error or "")
    assert backend.stopped.is_set()
    assert len(backend.motions()) == seen[0]  # nothing moved after the log changed
