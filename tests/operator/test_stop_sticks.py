"""A stop sticks to the work it was given for: every execution claimed and every raw move asked
for holds its own cancel token, and nothing asked for later (a claim of another plan, another
move) undoes a stop given to work already running or queued."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import numpy as np
from test_operator import ScriptedRobot

from hammr.audit import AuditLog
from hammr.errors import BackendError
from hammr.operator import Operator
from hammr.sim import MujocoBackend

WAIT = 120.0
"""Seconds a test waits at most for an event (generous: the machine is shared)."""


class HeldSim(MujocoBackend):
    """The simulator, holding the first camera capture on the robot thread after ``arm()``
    until ``go`` is set (so that a stop arrives while an execution runs, before it moves);
    counts motions."""

    def __init__(self) -> None:
        super().__init__(width=160, height=120)
        self.armed = False
        self.in_look = threading.Event()
        self.go = threading.Event()
        self.moves = 0
        self.stops = 0

    def stop(self) -> None:
        self.stops += 1
        super().stop()

    def get_camera_observation(self, camera: str) -> Any:
        if self.armed and threading.current_thread().name.startswith("hammr-robot"):
            self.armed = False
            self.in_look.set()
            self.go.wait(WAIT)
        return super().get_camera_observation(camera)

    def move_to_position(self, *args: Any, **kwargs: Any) -> Any:
        self.moves += 1
        return super().move_to_position(*args, **kwargs)


def _two_approved(tmp_path: Path) -> tuple[HeldSim, Operator, str, str]:
    robot = HeldSim()
    op = Operator(robot, audit=AuditLog(tmp_path / "audit.jsonl"))
    op.load_task("client", "reach_target", seed=0, variation=0)
    a = op.propose("client", "reach the red target").plan.digest
    b = op.propose("client", "touch the red target").plan.digest
    assert a != b
    op.approve(a, "alice")
    op.approve(b, "alice")
    return robot, op, a, b


def _start(op: Operator, digest: str, out: dict[str, Any]) -> threading.Thread:
    """Execute plan ``digest`` on a thread of its own; its result (or the BackendError of a
    robot thread closed before its turn) lands in ``out[digest]``."""

    def execute() -> None:
        try:
            out[digest] = op.execute("client", digest)
        except BackendError as exc:
            out[digest] = exc

    thread = threading.Thread(target=execute)
    thread.start()
    return thread


def test_a_claim_of_another_plan_does_not_undo_a_stop_of_the_running_one(tmp_path):
    robot, op, a, b = _two_approved(tmp_path)
    try:
        out: dict[str, Any] = {}
        robot.armed = True
        running = _start(op, a, out)
        assert robot.in_look.wait(WAIT)
        op.stop("alice")  # plan A is executing and has not moved yet
        claim_b = op.claim_execution("client", b)  # asked after the stop: B may run later
        robot.go.set()
        running.join(WAIT)
        assert not out[a].executed and robot.moves == 0
        assert out[a].execution is not None and out[a].execution.halted_by == "interrupted"
        result_b = op.execute_claimed(claim_b)  # its own token was never set: it runs
        assert result_b.executed and robot.moves > 0
    finally:
        robot.go.set()
        op.close()


def test_a_stop_cuts_short_an_execution_queued_behind_the_running_one(tmp_path):
    robot, op, a, b = _two_approved(tmp_path)
    try:
        out: dict[str, Any] = {}
        robot.armed = True
        first = _start(op, a, out)
        assert robot.in_look.wait(WAIT)
        second = _start(op, b, out)  # claimed and queued behind A on the robot thread
        while op.plans.get(b).status != "executing":
            second.join(0.01)
        op.stop("alice")
        robot.go.set()
        first.join(WAIT)
        second.join(WAIT)
        assert not out[a].executed and not out[b].executed and robot.moves == 0
    finally:
        robot.go.set()
        op.close()


class AskingRobot(ScriptedRobot):
    """A scripted robot whose first description of itself (``capabilities``, which a raw move
    asks for first, on the robot thread) waits until ``go`` is set: a move asked then is
    still waiting its turn."""

    def __init__(self) -> None:
        super().__init__()
        self.asked = threading.Event()
        self.go = threading.Event()

    @property  # type: ignore[override]
    def capabilities(self) -> Any:
        if not self.asked.is_set():
            self.asked.set()
            self.go.wait(WAIT)
        return ScriptedRobot.capabilities


def test_a_move_asked_before_a_stop_does_not_run_after_it(tmp_path):
    robot = AskingRobot()
    op = Operator(robot, audit=AuditLog(tmp_path / "audit.jsonl"), gated=False)
    results: dict[str, Any] = {}
    first = threading.Thread(
        target=lambda: results.setdefault("first", op.move("client", [0.4, 0.1, 0.3]))
    )
    first.start()
    assert robot.asked.wait(WAIT)  # the move was asked and waits for the robot
    op.stop("alice")
    gripped = threading.Thread(target=lambda: results.setdefault("grip", _grip(op)))
    gripped.start()  # work asked after the stop does not undo it for the move
    robot.go.set()
    first.join(WAIT)
    gripped.join(WAIT)
    assert results["first"].stopped and not results["first"].success
    assert ("move", None) not in robot.motions
    assert op.move("client", [0.4, -0.1, 0.3]).success  # asked after the stop: it moves
    assert np.allclose(robot.position, [0.4, -0.1, 0.3])
    op.close()


def _grip(op: Operator) -> Any:
    return op.gripper("client", "open")


def test_closing_cuts_short_the_running_and_the_queued_executions(tmp_path):
    robot, op, a, b = _two_approved(tmp_path)
    out: dict[str, Any] = {}
    robot.armed = True
    first = _start(op, a, out)
    assert robot.in_look.wait(WAIT)
    second = _start(op, b, out)
    while op.plans.get(b).status != "executing":
        second.join(0.01)
    closing = threading.Thread(target=op.close)
    closing.start()  # it finishes the queued calls: none of them may move the arm
    while not robot.stops:
        closing.join(0.01)
    robot.go.set()
    for thread in (first, second, closing):
        thread.join(WAIT)
    assert robot.moves == 0
    assert not out[a].executed
    assert isinstance(out[b], BackendError) or not out[b].executed  # closed before its turn
