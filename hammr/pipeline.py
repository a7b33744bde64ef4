"""run(): command -> plan -> approval -> sense -> perceive -> move -> EpisodeResult.

The one invariant holds here by construction: nothing touches the robot before the approval gate
has sealed exactly the plan that runs, and the Motion agent re-checks that seal before moving.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hammr.agents import (
    ExecutionResult,
    MotionAgent,
    PerceptionAgent,
    SceneEstimate,
    SensingAgent,
)
from hammr.approval import ApprovedPlan, Approver, request_approval
from hammr.audit import AuditLog
from hammr.backend import RobotBackend, TaskInfo
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.detector import Detector
from hammr.plan import Plan
from hammr.planner import Planner

__all__ = ["EpisodeResult", "run"]


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """Everything one run did.

    Attributes:
        command: the command as given.
        plan: the plan that was approved and executed (possibly edited during approval).
        approved: the approval seal.
        task: the task the backend loaded, or ``None`` when none was loaded.
        scene: the objects perception located (robot base frame), or ``None`` if it failed.
        execution: the Motion agent's result, or ``None`` if it never started.
        success: the task was solved: the backend reported it complete after some action, or
            reports it solved at the end.
        error: why the episode failed before or during motion, or ``None``.
        timings: wall seconds per stage (planning, approval, sensing, perception, motion,
            total).
        sim_time: robot seconds spent moving.
    """

    command: str
    plan: Plan
    approved: ApprovedPlan
    task: TaskInfo | None
    scene: SceneEstimate | None
    execution: ExecutionResult | None
    success: bool
    error: str | None = None
    timings: Mapping[str, float] = field(default_factory=dict)
    sim_time: float = 0.0

    def summary(self) -> str:
        """A few lines for a person."""
        t = self.timings
        lines = [
            f"Task:     {self.plan.task} ({self.plan.risk.name} risk), approved by "
            f"{self.approved.approver}",
            f"Result:   {'SUCCESS' if self.success else 'FAILED'}"
            + (f" - {self.error}" if self.error else ""),
            f"Time:     {t.get('total', 0.0):.2f} s wall (planning {t.get('planning', 0.0):.3f},"
            f" sensing {t.get('sensing', 0.0):.2f}, perception {t.get('perception', 0.0):.2f},"
            f" motion {t.get('motion', 0.0):.2f}); {self.sim_time:.1f} s of robot motion",
        ]
        return "\n".join(lines)


def run(
    command: str | Plan,
    *,
    approve: Approver,
    backend: RobotBackend | None = None,
    planner: Planner | None = None,
    detector: Detector | None = None,
    audit: AuditLog | str | os.PathLike[str] | None = None,
    seed: int | None = None,
    variation: int | None = None,
    load_task: bool = True,
    cameras: Sequence[str] | None = None,
    on_task_loaded: Callable[[TaskInfo], object] | None = None,
) -> EpisodeResult:
    """Plan ``command``, ask ``approve``, then sense, perceive and move.

    Args:
        command: the instruction in words, or a Plan made earlier.
        approve: the approver (a person's console, ``auto_approve(...)``, ...); it sees the
            plan and decides. A rejection raises ApprovalError and nothing runs.
        backend: the robot; ``None`` builds the simulated Panda (``MujocoBackend``).
        planner: the planner (``None``: the rule-based Planner).
        detector: the 2D detector for perception (``None``: the embedded colour detector).
        audit: an AuditLog or a path for one; ``None`` records nothing.
        seed, variation: passed to ``backend.load_task``. On the simulated backend a
            variation is chosen to match the plan (its colour and block count) when none is
            given.
        load_task: load the plan's task first (``False`` works in the scene as it is).
        cameras: cameras to capture (``None``: front, overhead and wrist where present).
        on_task_loaded: called with the TaskInfo right after the task is loaded (e.g. to start
            recording a video).

    Raises:
        ApprovalError: the plan was rejected, or approval failed.
        PlanningError: the command could not be planned.
    """
    started = time.perf_counter()
    timings: dict[str, float] = {}
    log = audit if isinstance(audit, AuditLog) or audit is None else AuditLog(audit)
    planner = planner or Planner()

    t = time.perf_counter()
    plan = command if isinstance(command, Plan) else planner.plan(command)
    text = plan.command
    timings["planning"] = time.perf_counter() - t

    robot = backend if backend is not None else _default_backend()
    # Settled before anyone is asked: edits change parameters and steps, never the task.
    chosen = variation
    if load_task and variation is None:
        chosen = _matching_variation(robot, plan)
    elif load_task:
        _check_variation(robot, plan, variation)

    t = time.perf_counter()
    approved = request_approval(plan, approve, planner=planner, audit=log)
    plan = approved.plan
    timings["approval"] = time.perf_counter() - t

    sensing = SensingAgent(robot, cameras)
    t = time.perf_counter()
    task: TaskInfo | None = None
    if load_task:
        task = sensing.load_task(plan.task, seed=seed, variation=chosen)
        if log is not None:
            log.record("task_loaded", name=task.name, variation=task.variation, seed=task.seed)
        if on_task_loaded is not None:
            on_task_loaded(task)
    observed = sensing.capture(task)
    timings["sensing"] = time.perf_counter() - t

    perception = PerceptionAgent(detector)
    t = time.perf_counter()
    try:
        scene = perception.perceive(observed.observations, plan, task=task, state=robot.get_state())
    except PerceptionError as exc:
        timings["perception"] = time.perf_counter() - t
        timings["total"] = time.perf_counter() - started
        if log is not None:
            log.record("perception_failed", digest=plan.digest, error=str(exc))
        return EpisodeResult(text, plan, approved, task, None, None, False, str(exc), timings)
    timings["perception"] = time.perf_counter() - t
    if log is not None:
        log.record("perceived", digest=plan.digest, objects=scene.summary())

    def relocate(current_plan: Plan, current: SceneEstimate) -> SceneEstimate:
        """Look again between stack cycles: capture every camera, re-locate the blocks."""
        observations = sensing.capture(task).observations
        return perception.relocate(observations, current_plan, current, state=robot.get_state())

    t = time.perf_counter()
    execution = MotionAgent(robot, audit=log, relocate=relocate).execute(approved, scene)
    timings["motion"] = time.perf_counter() - t
    success = execution.task_completed or _scored(robot)
    timings["total"] = time.perf_counter() - started
    if log is not None:
        log.record("episode", digest=plan.digest, success=success, timings=timings)
    return EpisodeResult(
        text,
        plan,
        approved,
        task,
        scene,
        execution,
        success,
        execution.error,
        timings,
        execution.sim_time,
    )


def _scored(robot: RobotBackend) -> bool:
    """TRANSITIONAL: the backend's own scorer where it has one (moves to hammr.backend.Scorer)."""
    score = getattr(robot, "task_success", None)
    return bool(score()) if callable(score) else False


def _default_backend() -> RobotBackend:
    from hammr.sim import MujocoBackend

    return MujocoBackend()


def _check_variation(robot: RobotBackend, plan: Plan, variation: int | None) -> None:
    """On the simulated backend, refuse a variation the plan's task does not have."""
    from hammr.sim import MujocoBackend

    if not isinstance(robot, MujocoBackend):
        return
    from hammr.sim.tasks import get_task

    n = get_task(plan.task).num_variations
    if isinstance(variation, bool) or not isinstance(variation, int) or not 0 <= variation < n:
        raise InvalidInputError(
            f"variation must be an integer from 0 to {n - 1} for {plan.task}, got {variation!r}."
        )


def _matching_variation(robot: RobotBackend, plan: Plan) -> int | None:
    """On the simulated backend, the first task variation whose parameters match the plan."""
    from hammr.sim import MujocoBackend

    if not isinstance(robot, MujocoBackend):
        return None
    from hammr.sim.tasks import get_task

    task = get_task(plan.task)
    wanted: dict[str, Any] = {}
    if plan.color is not None:
        wanted["color"] = plan.color
    if plan.task == "stack_blocks":
        wanted["num_blocks"] = plan.count
    for v in range(task.num_variations):
        params = task.parameters(v)
        if all(params.get(k) == value for k, value in wanted.items() if k in params):
            return v
    raise InvalidInputError(
        f"The simulated {plan.task} task has no variation with {wanted}; change the command."
    )
