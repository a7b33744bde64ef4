"""run(): command -> plan -> approval -> sense -> perceive -> move -> EpisodeResult.

The one invariant holds here by construction: nothing touches the robot before the approval gate
has sealed exactly the plan that runs, and the Motion agent re-checks that seal before moving.

Scoring stays apart from the agents: ``run()`` holds the :class:`~hammr.backend.Scorer` (when
there is one), asks it after every robot action and once at the end, and reports whether the
plan *executed* and whether the scorer judged the task *solved* separately.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hammr.agents import (
    ActionRecord,
    ExecutionResult,
    MotionAgent,
    PerceptionAgent,
    SceneEstimate,
    SensingAgent,
)
from hammr.approval import ApprovedPlan, Approver, request_approval
from hammr.audit import AuditLog
from hammr.backend import RobotBackend, Scorer, TaskInfo
from hammr.backend_compat import adapt
from hammr.errors import InvalidInputError, PerceptionError, VariationError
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
        executed: every step of the plan was carried out and succeeded.
        solved: the scorer judged the task solved after some action or at the end (as in
            RLBench, a task solved for a moment counts: a button springs back once released);
            ``False`` when it never did; ``None`` when there was no scorer (a real robot
            without one).
        error: why the episode failed before or during motion; ``None`` exactly when
            ``executed``.
        timings: wall seconds per stage (planning, approval, sensing, perception, motion,
            total).
        sim_time: robot seconds spent moving.
        solved_at: index of the plan step during whose actions the scorer first judged the
            task solved, or ``None``.

    ``success`` (a property) is ``executed and solved is not False``: the plan ran to the end
    and no scorer said the task is unsolved. It is never true with an error set.
    """

    command: str
    plan: Plan
    approved: ApprovedPlan
    task: TaskInfo | None
    scene: SceneEstimate | None
    execution: ExecutionResult | None
    executed: bool
    solved: bool | None
    error: str | None = None
    timings: Mapping[str, float] = field(default_factory=dict)
    sim_time: float = 0.0
    solved_at: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.executed, bool) or not (
            self.solved is None or isinstance(self.solved, bool)
        ):
            raise InvalidInputError("executed must be a bool and solved a bool or None.")
        if self.executed and self.error is not None:
            raise InvalidInputError(
                f"An episode that executed in full has no error, got {self.error!r}."
            )
        if not self.executed and not self.error:
            raise InvalidInputError("An episode that did not execute must say why (error).")
        if self.executed and (self.execution is None or not self.execution.success):
            raise InvalidInputError("executed needs an execution whose every step succeeded.")
        if self.solved_at is not None and self.solved is not True:
            raise InvalidInputError("solved_at is set only when the task was solved.")

    @property
    def success(self) -> bool:
        """The plan executed in full and no scorer judged the task unsolved."""
        return self.executed and self.solved is not False

    def summary(self) -> str:
        """A few lines for a person."""
        t = self.timings
        lines = [
            f"Task:     {self.plan.task} ({self.plan.risk.name} risk), approved by "
            f"{self.approved.approver}",
            f"Result:   {'SUCCESS' if self.success else 'FAILED'}"
            + f" (executed: {'yes' if self.executed else 'no'}, solved: "
            + ("not scored" if self.solved is None else "yes" if self.solved else "no")
            + ")"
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
    scorer: Scorer | None = None,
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
        backend: the robot; ``None`` builds the simulated Panda (``MujocoBackend``). A
            version-1 backend is wrapped by :func:`hammr.backend_compat.adapt` (pass
            ``adapt(old, gripper=...)`` yourself when it cannot say its gripper).
        scorer: judges whether the task is solved, asked after every robot action and at the
            end (never shown to the agents). ``None``: the simulator's own scorer when
            ``backend`` is ``None`` (run() built it), else no scoring (``solved`` is ``None``).
        planner: the planner (``None``: the rule-based Planner).
        detector: the 2D detector for perception (``None``: the embedded colour detector).
        audit: an AuditLog or a path for one; ``None`` records nothing.
        seed, variation: passed to ``backend.load_task``. When no variation is given and the
            backend enumerates its variations (``task_variations``), the first one matching the
            plan (its colour and block count) is chosen; a variation the backend lacks is
            refused before approval is asked.
        load_task: load the plan's task first (``False`` works in the scene as it is).
        cameras: cameras to capture (``None``: front, overhead and wrist where present).
        on_task_loaded: called with the TaskInfo right after the task is loaded (e.g. to start
            recording a video).

    Raises:
        ApprovalError: the plan was rejected, or approval failed.
        PlanningError: the command could not be planned.
        InvalidInputError: ``backend`` is no robot backend (or a version-1 one of unknown
            gripper), a variation the backend lacks, or no variation matches the plan (all
            raised before approval is asked).
    """
    started = time.perf_counter()
    timings: dict[str, float] = {}
    log = audit if isinstance(audit, AuditLog) or audit is None else AuditLog(audit)
    planner = planner or Planner()

    t = time.perf_counter()
    plan = command if isinstance(command, Plan) else planner.plan(command)
    text = plan.command
    timings["planning"] = time.perf_counter() - t

    if backend is None:
        robot, own_scorer = _default_backend()
        scorer = scorer if scorer is not None else own_scorer
    else:
        robot = adapt(backend, audit=log)  # a version-1 backend is wrapped, a non-backend refused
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
        solved = _judge(scorer)
        return EpisodeResult(
            text, plan, approved, task, None, None, False, solved, str(exc), timings
        )
    timings["perception"] = time.perf_counter() - t
    if log is not None:
        log.record("perceived", digest=plan.digest, objects=scene.summary())

    def relocate(current_plan: Plan, current: SceneEstimate) -> SceneEstimate:
        """Look again between stack cycles: capture every camera, re-locate the blocks."""
        observations = sensing.capture(task).observations
        return perception.relocate(observations, current_plan, current, state=robot.get_state())

    watch = _ScoreWatch(scorer)
    t = time.perf_counter()
    agent = MotionAgent(robot, audit=log, relocate=relocate, after_action=watch)
    execution = agent.execute(approved, scene)
    timings["motion"] = time.perf_counter() - t
    solved = watch.final()
    timings["total"] = time.perf_counter() - started
    result = EpisodeResult(
        text,
        plan,
        approved,
        task,
        scene,
        execution,
        execution.success,
        solved,
        execution.error,
        timings,
        execution.sim_time,
        watch.solved_at,
    )
    if log is not None:
        log.record(
            "episode",
            digest=plan.digest,
            success=result.success,
            executed=result.executed,
            solved=result.solved,
            solved_at=result.solved_at,
            timings=timings,
        )
    return result


class _ScoreWatch:
    """Asks the scorer after every robot action; remembers the first step that solved it."""

    def __init__(self, scorer: Scorer | None) -> None:
        self.scorer = scorer
        self.solved_at: int | None = None

    def __call__(self, action: ActionRecord) -> None:
        if self.solved_at is None and _judge(self.scorer):
            self.solved_at = action.step

    def final(self) -> bool | None:
        """The verdict: solved after some action, or now; ``None`` without a scorer."""
        if self.scorer is None:
            return None
        return self.solved_at is not None or bool(_judge(self.scorer))


def _judge(scorer: Scorer | None) -> bool | None:
    return None if scorer is None else bool(scorer.task_success())


def _default_backend() -> tuple[RobotBackend, Scorer]:
    from hammr.sim import MujocoBackend

    backend = MujocoBackend()
    return backend, backend.scorer


def _variations(robot: RobotBackend, plan: Plan) -> tuple[Mapping[str, object], ...]:
    """The backend's variations of the plan's task (empty when it does not enumerate them)."""
    return tuple(robot.task_variations(plan.task))


def _check_variation(robot: RobotBackend, plan: Plan, variation: int | None) -> None:
    """Refuse a variation the backend's task lacks (when the backend enumerates them)."""
    n = len(_variations(robot, plan))
    if n == 0:
        return
    if isinstance(variation, bool) or not isinstance(variation, int) or not 0 <= variation < n:
        raise VariationError(
            f"variation must be an integer from 0 to {n - 1} for {plan.task}, got {variation!r}."
        )


def _matching_variation(robot: RobotBackend, plan: Plan) -> int | None:
    """The first variation of the backend's task whose parameters match the plan, or ``None``
    when the backend does not enumerate its variations."""
    variations = _variations(robot, plan)
    if not variations:
        return None
    wanted: dict[str, Any] = {}
    if plan.color is not None:
        wanted["color"] = plan.color
    if plan.task == "stack_blocks":
        wanted["num_blocks"] = plan.count
    for v, params in enumerate(variations):
        if all(params.get(k) == value for k, value in wanted.items() if k in params):
            return v
    raise VariationError(
        f"The backend's {plan.task} task has no variation with {wanted}; change the command."
    )
