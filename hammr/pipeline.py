"""run(): command -> plan -> sense, perceive -> approval -> look again, move -> EpisodeResult.

The one invariant holds here by construction: nothing touches the robot before the approval gate
has sealed exactly the plan that runs, and the Motion agent re-checks that seal before moving.

Scoring stays apart from the agents: ``run()`` holds the :class:`~hammr.backend.Scorer` (when
there is one), asks it after every robot action and once at the end, and reports whether the
plan *executed* and whether the scorer judged the task *solved* separately.
"""

from __future__ import annotations

import math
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
from hammr.agents.detections import detection_image
from hammr.agents.motion import CancelToken
from hammr.approval import (
    ApprovedPlan,
    Approver,
    RecoveryPlan,
    derive,
    propose_recovery,
    request_approval,
)
from hammr.audit import AuditLog
from hammr.backend import Observation, RobotBackend, Scorer, TaskInfo
from hammr.backend_checks import checked_capabilities, checked_state
from hammr.backend_compat import adapt
from hammr.backend_view import ProtocolView
from hammr.errors import (
    ApprovalError,
    BackendError,
    EditError,
    HammrError,
    InvalidInputError,
    PerceptionError,
    PlanningError,
    VariationError,
)
from hammr.grounded import DEFAULT_TOLERANCE, GroundedPlan
from hammr.perception.detector import Detector
from hammr.plan import Plan
from hammr.planner import Planner
from hammr.progress import ProgressCallback, Reporter

__all__ = ["EpisodeResult", "matching_variation", "plan_wants", "run", "variation_fits"]


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """Everything one run did.

    Attributes:
        command: the command as given.
        plan: the plan that was approved and executed (possibly edited during approval).
        approved: the approval seal, or ``None`` when the episode ended before approval (in
            the grounded order, perception failed or the backend faulted while looking).
        task: the task the backend loaded, or ``None`` when none was loaded.
        scene: the objects located (robot base frame): in the grounded order by perception
            before approval, in the ungrounded order by the Motion agent's own look before its
            first motion; ``None`` if that failed.
        execution: the Motion agent's result, or ``None`` if it never started.
        executed: every step of the plan was carried out and succeeded.
        solved: the scorer judged the task solved after some action or at the end (as in
            RLBench, a task solved for a moment counts: a button springs back once released);
            ``False`` when it never did; ``None`` when there was no scorer (a real robot
            without one).
        error: why the episode failed before or during motion; ``None`` exactly when
            ``executed``.
        recovery: after a halt that moved the arm, a recovery (rise, carry over where the
            motion began, open the gripper) offered for its own approval, or ``None``; it never
            runs unless approved (:func:`hammr.approval.approve_recovery`,
            :meth:`hammr.agents.MotionAgent.recover`).
        timings: wall seconds per stage (planning, approval, sensing, perception, motion,
            total); the Motion agent's own look is part of ``motion``, and in the ungrounded
            order ``sensing`` is loading the task only.
        sim_time: robot seconds spent moving.
        solved_at: index of the plan step during whose actions the scorer first judged the
            task solved, or ``None``.

    ``success`` (a property) is ``executed and solved is not False``: the plan ran to the end
    and no scorer said the task is unsolved. It is never true with an error set.
    """

    command: str
    plan: Plan
    approved: ApprovedPlan | None
    task: TaskInfo | None
    scene: SceneEstimate | None
    execution: ExecutionResult | None
    executed: bool
    solved: bool | None
    error: str | None = None
    timings: Mapping[str, float] = field(default_factory=dict)
    sim_time: float = 0.0
    solved_at: int | None = None
    interrupted: bool = False
    recovery: RecoveryPlan | None = None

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
            f"Task:     {self.plan.task} ({self.plan.risk.name} risk), "
            + (
                f"approved by {self.approved.approver}"
                if self.approved is not None
                else "not approved"
            ),
            f"Result:   {'SUCCESS' if self.success else 'FAILED'}"
            + f" (executed: {'yes' if self.executed else 'no'}, solved: "
            + ("not scored" if self.solved is None else "yes" if self.solved else "no")
            + ")"
            + (f" - {self.error}" if self.error else ""),
            f"Time:     {t.get('total', 0.0):.2f} s wall: planning {t.get('planning', 0.0):.3f},"
            f" waiting for approval {t.get('approval', 0.0):.2f}, robot work"
            f" {self.robot_work_time:.2f} (sensing {t.get('sensing', 0.0):.2f}, perception"
            f" {t.get('perception', 0.0):.2f}, motion {t.get('motion', 0.0):.2f});"
            f" {self.sim_time:.1f} s of robot motion",
        ]
        return "\n".join(lines)

    @property
    def waiting_time(self) -> float:
        """Wall seconds spent waiting for the approver (the person), apart from robot work."""
        return float(self.timings.get("approval", 0.0))

    @property
    def robot_work_time(self) -> float:
        """Wall seconds of robot work: sensing, perception and motion (looks before and after
        approval included)."""
        return float(sum(self.timings.get(k, 0.0) for k in ("sensing", "perception", "motion")))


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
    grounded: bool = True,
    tolerance: float = DEFAULT_TOLERANCE,
    cancel: CancelToken | None = None,
    progress: ProgressCallback | None = None,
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
        grounded: the grounded order (default): load the task, sense and perceive first
            (none of which moves the arm), and show the approver the grounded plan: which
            located object each step acts on, its tool goals, speeds, the tolerance and the
            image with the detections drawn. The seal covers it; after approval the Motion
            agent looks again itself, before its first motion, and the scene must still match
            within ``tolerance``. ``False``: the ungrounded order (approve the plan's words,
            then load the task and move: the Motion agent's own look before its first motion
            is the one capture and perception, and ``EpisodeResult.scene`` is what it saw).
        tolerance: how far (m) objects and goals may drift from the grounded plan approved.
        cancel: a token (``threading.Event``) checked before every robot action; set, it stops
            the arm and the episode ends ``interrupted``. Ctrl-C during sensing, perception or
            motion does the same.
        progress: called with a :class:`~hammr.progress.RunEvent` as each stage and each
            plan step starts and ends: planning, sensing, perception, approval, motion in the
            grounded order; planning, approval, sensing (the task loaded; with ``load_task``
            only), motion in the ungrounded order. Inside motion, in either order, the stage
            ``look`` is the Motion agent's own look before its first motion (its frames and
            the objects it located).

    Any exception or malformed result from the backend (a camera frame or a state of the wrong
    type, shape or dtype, its capabilities, a reachability answer or a ``protocol_version``
    included, :mod:`hammr.backend_checks`) halts the episode, calls
    ``backend.stop()``, records ``execution_halted`` with the cause and returns a failed
    EpisodeResult; the arm stays where it stopped (recovery is a new plan, approved anew).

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
    if not isinstance(grounded, bool):
        raise InvalidInputError("grounded must be True or False.")
    report = Reporter(progress, started)

    t = time.perf_counter()
    report.started_stage("planning", command if isinstance(command, Plan) else None)
    plan = command if isinstance(command, Plan) else planner.plan(command)
    plan = derive(plan)  # refused here, before any backend is touched, if forged
    text = plan.command
    timings["planning"] = time.perf_counter() - t
    report.finished_stage("planning", timings["planning"], plan=plan)

    if backend is None:
        robot, own_scorer = _default_backend()
        scorer = scorer if scorer is not None else own_scorer
    else:
        try:  # a version-1 backend is wrapped, a non-backend refused (InvalidInputError)
            robot = adapt(backend, audit=log)
        except BackendError as exc:  # a backend whose answers about itself are malformed
            return _refused_backend(backend, text, plan, scorer, log, timings, started, exc)
    robot = ProtocolView(robot)  # the agents get the protocol only: no ground truth, no scorer
    try:
        # Settled before anyone is asked: edits change parameters and steps, never the task.
        chosen = variation
        if load_task and variation is None:
            chosen = matching_variation(robot, plan)
        elif load_task:
            _check_variation(robot, plan, variation)
        gripper, capabilities = robot.gripper, checked_capabilities(robot.capabilities)
    except (InvalidInputError, PlanningError):
        raise  # the caller's variation, or a command the backend's task cannot do
    except Exception as exc:  # the backend failed or answered nonsense before anyone was asked
        return _refused_backend(backend, text, plan, scorer, log, timings, started, exc)

    episode = _Episode(text, plan, robot, scorer, log, timings, started, report)
    sensing = SensingAgent(robot, cameras)
    perception = PerceptionAgent(detector, gripper=gripper, capabilities=capabilities)
    agent_options: dict[str, Any] = {"audit": log, "perception": perception, "cameras": cameras}
    task: TaskInfo | None = None
    scene: SceneEstimate | None = None
    approved: ApprovedPlan | None = None
    try:
        if grounded:
            task, scene, shown = _look(
                episode, sensing, perception, load_task, seed, chosen, on_task_loaded
            )
            if scene is None:
                return episode.ended(None, task, None, f"{shown}")
            looker = MotionAgent(robot, **agent_options)
            front: Observation | None = shown[0] if shown else None

            def ground(p: Plan) -> GroundedPlan:
                assert scene is not None
                bare = looker.ground(p, scene, tolerance=tolerance)
                if front is None:
                    return bare
                image = detection_image(front, bare.objects)
                fields = {n: getattr(bare, n) for n in GroundedPlan.model_fields if n != "digest"}
                return GroundedPlan(**{**fields, "image": image})  # its digest computed anew

            t = time.perf_counter()
            report.started_stage("approval")
            approved = request_approval(plan, approve, planner=planner, audit=log, ground=ground)
            plan = approved.plan
            timings["approval"] = time.perf_counter() - t
            report.finished_stage("approval", timings["approval"], plan=plan)
            # a person may have taken a while: the Motion agent looks again before it moves
        else:
            t = time.perf_counter()
            report.started_stage("approval")
            approved = request_approval(plan, approve, planner=planner, audit=log)
            plan = approved.plan
            timings["approval"] = time.perf_counter() - t
            report.finished_stage("approval", timings["approval"], plan=plan)
            if load_task:  # the Motion agent's own look below is the one capture and perception
                t = time.perf_counter()
                report.started_stage("sensing")
                task = _load(episode, sensing, seed, chosen, on_task_loaded)
                timings["sensing"] = time.perf_counter() - t
                report.finished_stage("sensing", timings["sensing"], detail="task loaded")

        def relocate(current_plan: Plan, current: SceneEstimate) -> SceneEstimate:
            """Look again between stack cycles: capture every camera, re-locate the blocks."""
            observations = sensing.capture(task).observations
            state = robot.get_state()
            return perception.relocate(observations, current_plan, current, state=state)

        watch = _ScoreWatch(scorer)
        t = time.perf_counter()
        report.started_stage("motion")
        agent = MotionAgent(
            robot,
            relocate=relocate,
            after_action=watch,
            on_step=report.step,
            on_look=report.look,
            **agent_options,
        )
        home = _tool_position(robot)  # where the episode's motion begins: the safe place
        execution = agent.execute(approved, scene, cancel=cancel, task=task)
        timings["motion"] = time.perf_counter() - t
        report.finished_stage("motion", timings["motion"])
        if scene is None:  # the ungrounded order: what the agent's look saw is the scene
            scene = execution.scene
    except KeyboardInterrupt:
        problem = episode.halt()
        episode.record("interrupted", digest=plan.digest, stop_error=problem)
        if approved is None:
            raise
        return episode.ended(
            approved, task, scene, "Interrupted: the arm was stopped.", interrupted=True
        )
    except (ApprovalError, InvalidInputError, PlanningError, EditError):
        raise  # a decision or the caller's own input: nothing moved, the caller must know
    except Exception as exc:  # the backend failed or answered nonsense: halt, no traceback
        problem = episode.halt()
        if isinstance(exc, HammrError):
            cause = str(exc)
        else:
            cause = f"The robot backend failed: {type(exc).__name__}: {exc}"
        episode.record(
            "execution_halted", digest=plan.digest, cause="fault", error=cause, stop_error=problem
        )
        return episode.ended(approved, task, scene, cause)
    if execution.interrupted:
        episode.record("interrupted", digest=plan.digest, step=execution.failed_step)
    solved = watch.final()
    recovery = None
    if not execution.success and execution.outcomes and execution.sim_time > 0:
        recovery = _offer_recovery(robot, home, approved.digest, execution.error or "halted")
        if recovery is not None:
            episode.record("recovery_proposed", digest=recovery.digest, recovery=recovery)
    timings["total"] = time.perf_counter() - started
    result = EpisodeResult(
        text,
        approved.plan,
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
        execution.interrupted,
        recovery,
    )
    episode.record(
        "episode",
        digest=plan.digest,
        success=result.success,
        executed=result.executed,
        solved=result.solved,
        solved_at=result.solved_at,
        interrupted=result.interrupted,
        timings=timings,
    )
    return result


def _refused_backend(
    backend: object,
    command: str,
    plan: Plan,
    scorer: Scorer | None,
    log: AuditLog | None,
    timings: dict[str, float],
    started: float,
    fault: Exception,
) -> EpisodeResult:
    """The failed, recorded episode of a backend refused before anyone was asked (it failed,
    or its own answers about itself are malformed): it is stopped, and nothing moved."""
    if isinstance(fault, HammrError):
        cause = str(fault)
    else:
        cause = f"The robot backend failed: {type(fault).__name__}: {fault}"
    problem = None
    stop = getattr(backend, "stop", None)
    if callable(stop):
        try:
            stop()
        except Exception as exc:  # recorded, never raised
            problem = f"{type(exc).__name__}: {exc}"
    if log is not None:
        log.record(
            "execution_halted",
            digest=plan.digest,
            cause="fault",
            error=cause,
            stop_error=problem,
        )
    timings["total"] = time.perf_counter() - started
    return EpisodeResult(command, plan, None, None, None, None, False, None, cause, dict(timings))


def _tool_position(robot: RobotBackend) -> tuple[float, float, float] | None:
    """The tool's measured position, or ``None`` when the backend cannot say."""
    try:
        p = [float(v) for v in robot.get_state().tool_position]
    except Exception:  # a faulty backend: no position, so no recovery to offer
        return None
    if len(p) != 3 or not all(math.isfinite(v) for v in p):
        return None
    return (p[0], p[1], p[2])


def _offer_recovery(
    robot: RobotBackend,
    home: tuple[float, float, float] | None,
    digest: str,
    reason: str,
) -> RecoveryPlan | None:
    """After a halt that moved the arm: rise, carry over where motion began, open. It needs
    its own approval (:func:`hammr.approval.approve_recovery`); nothing runs it here."""
    here = _tool_position(robot)
    if here is None or home is None:
        return None
    try:
        return propose_recovery(here, home, from_digest=digest, reason=reason[:2000])
    except InvalidInputError:
        return None


@dataclass
class _Episode:
    """What run() needs to end an episode early (a failure, a fault, an interruption)."""

    command: str
    plan: Plan
    robot: RobotBackend
    scorer: Scorer | None
    log: AuditLog | None
    timings: dict[str, float]
    started: float
    report: Reporter

    def record(self, event: str, **data: Any) -> None:
        if self.log is not None:
            self.log.record(event, **data)

    def halt(self) -> str | None:
        """Ask the robot to hold where it is; what went wrong, or ``None``."""
        try:
            self.robot.stop()
        except Exception as exc:  # recorded by the caller, never raised
            return f"{type(exc).__name__}: {exc}"
        return None

    def ended(
        self,
        approved: ApprovedPlan | None,
        task: TaskInfo | None,
        scene: SceneEstimate | None,
        error: str,
        event: str | None = None,
        *,
        interrupted: bool = False,
    ) -> EpisodeResult:
        self.timings["total"] = time.perf_counter() - self.started
        if event is not None:
            self.record(event, digest=self.plan.digest, error=error)
        try:
            solved = _judge(self.scorer)
        except Exception:  # a scorer failing after a fault says nothing about the task
            solved = None
        plan = approved.plan if approved is not None else self.plan
        return EpisodeResult(
            self.command,
            plan,
            approved,
            task,
            scene,
            None,
            False,
            solved,
            error,
            dict(self.timings),
            interrupted=interrupted,
        )


def _load(
    episode: _Episode,
    sensing: SensingAgent,
    seed: int | None,
    variation: int | None,
    on_task_loaded: Callable[[TaskInfo], object] | None,
) -> TaskInfo:
    """Load the plan's task (never moves a real arm), recorded; tells ``on_task_loaded``."""
    task = sensing.load_task(episode.plan.task, seed=seed, variation=variation)
    episode.record("task_loaded", name=task.name, variation=task.variation, seed=task.seed)
    if on_task_loaded is not None:
        on_task_loaded(task)
    return task


def _look(
    episode: _Episode,
    sensing: SensingAgent,
    perception: PerceptionAgent,
    load_task: bool,
    seed: int | None,
    variation: int | None,
    on_task_loaded: Callable[[TaskInfo], object] | None,
) -> tuple[TaskInfo | None, SceneEstimate | None, Any]:
    """Load the task (never moves a real arm), capture and perceive: ``(task, scene, what)``,
    where ``what`` is the observations, or the error text when perception failed."""
    timings = episode.timings
    report = episode.report
    t = time.perf_counter()
    report.started_stage("sensing")
    task: TaskInfo | None = None
    if load_task:
        task = _load(episode, sensing, seed, variation, on_task_loaded)
    observed = sensing.capture(task)
    timings["sensing"] = time.perf_counter() - t
    report.finished_stage("sensing", timings["sensing"], sensed=observed)
    t = time.perf_counter()
    report.started_stage("perception")
    state = checked_state(episode.robot.get_state())
    try:
        scene = perception.perceive(observed.observations, episode.plan, task=task, state=state)
    except PerceptionError as exc:
        timings["perception"] = time.perf_counter() - t
        report.finished_stage("perception", timings["perception"], detail=str(exc))
        episode.record("perception_failed", digest=episode.plan.digest, error=str(exc))
        return task, None, str(exc)
    timings["perception"] = time.perf_counter() - t
    report.finished_stage("perception", timings["perception"], scene=scene)
    episode.record("perceived", digest=episode.plan.digest, objects=scene.summary())
    return task, scene, observed.observations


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


def matching_variation(robot: RobotBackend, plan: Plan) -> int | None:
    """The first variation of the backend's task whose parameters match the plan, or ``None``
    when the backend does not enumerate its variations."""
    variations = _variations(robot, plan)
    if not variations:
        return None
    for v, params in enumerate(variations):
        if variation_fits(params, plan):
            return v
    raise VariationError(
        f"The backend's {plan.task} task has no variation with {plan_wants(plan)}; change the "
        "command."
    )


def plan_wants(plan: Plan) -> dict[str, Any]:
    """What of a variation's parameters ``plan`` decides: its colour, its block count (stack
    tasks) and its destination, where it names them."""
    wanted: dict[str, Any] = {}
    if plan.color is not None:
        wanted["color"] = plan.color
    if plan.task == "stack_blocks":
        wanted["num_blocks"] = plan.count
    if plan.destination is not None:  # a task whose variations name a destination (place_on)
        wanted["destination"] = plan.destination
    return wanted


def variation_fits(params: Mapping[str, object], plan: Plan) -> bool:
    """Whether a variation with parameters ``params`` is one ``plan`` can run in: each
    parameter the plan decides that the variation states is the plan's."""
    return all(params.get(k) == value for k, value in plan_wants(plan).items() if k in params)
