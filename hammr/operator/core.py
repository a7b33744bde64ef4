"""Operator: the one core an MCP server and a browser console share to hold one robot.

It keeps the plans by digest (:class:`~hammr.operator.plans.PlanBook`), takes the operator's
decisions (only from the program that runs it: its console, or the approval callback it was
given; no request of a client can approve), executes exactly an approved plan with the core's
own agents, stops the arm at once, opens and closes manual sessions, lets one controller hold
the robot at a time, and writes all of it into an audit log.

An operator may look first: :meth:`Operator.preview` grounds a plan in the scene (which object
each step acts on, the tool goals, the speeds, an image), and an approval given then holds the
execution to that grounded plan within its tolerance.

Every backend call runs on the robot's own thread (:class:`~hammr.operator.robot.RobotThread`),
except ``stop``. An approval is used once: executing a plan again needs a new one. Every change
of a plan's status (a decision, the claim of an execution, its end) is one atomic step under the
core's lock and the plan book's compare-and-set, so two requests racing on one plan end with at
most one execution and a :class:`~hammr.operator.plans.PlanStateError` for the other. A stop
cuts the running plan short; its remaining steps never run.

A stop sticks to the work it was given for. Every execution claimed and every raw move or
gripper action asked for holds a cancel token of its own from the moment it is asked until it
ends; :meth:`Operator.stop` sets every such token and the guard's flag (the
:class:`~hammr.operator.guard.StopGuard` refuses motion while it is set). Only the start of a
piece of work on the robot thread (where work runs one piece at a time) clears the guard's flag,
and only when that work's own token is not set: a later claim, move or request can never undo a
stop given to work already running or queued.

``gated=False`` (trusted set-ups only) executes plans and raw moves without an operator's
decision; the audit log says so at start and in every execution's approver name.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from hammr.approval import ApprovedPlan, Approver, Decision, request_approval
from hammr.audit import AuditLog
from hammr.backend import (
    GRIPPER_ACTIONS,
    Capabilities,
    GripperResult,
    MoveResult,
    Observation,
    RobotBackend,
    RobotState,
    Scorer,
    TaskInfo,
)
from hammr.backend_checks import checked_observation, checked_state
from hammr.errors import ApprovalError, InvalidInputError
from hammr.grounded import GroundedPlan
from hammr.operator import limits
from hammr.operator.control import ControlLease
from hammr.operator.grounding import differences, preview
from hammr.operator.guard import StopGuard
from hammr.operator.manual import Bounds, ManualSession
from hammr.operator.plans import PlanBook, PlanRecord, PlanStateError, PlanStatus, refusal
from hammr.operator.robot import RobotThread
from hammr.perception.detector import Detector
from hammr.perception.ground import Object3D
from hammr.pipeline import EpisodeResult, matching_variation, plan_wants, run, variation_fits
from hammr.plan import Plan
from hammr.planner import Planner

__all__ = ["UNGATED_APPROVER", "ExecutionClaim", "Operator"]

T = TypeVar("T")

UNGATED_APPROVER = "ungated (trusted set-up: no operator review)"
"""The approver name of every execution of an ungated operator core."""


class Operator:
    """The operator's side of one robot.

    Args:
        backend: the robot.
        audit: where every plan, decision, call and action is recorded.
        approver: the operator's approval callback, asked when a plan without a decision is
            executed (it may edit; an edited plan has a new digest that must be executed by
            name). ``None``: plans wait for :meth:`approve` (a console) and are refused until
            then.
        planner: makes plans and edits (``None``: the rule-based Planner).
        detector: perception's 2D detector (``None``: the embedded colour detector).
        gated: ``False`` executes plans and raw moves with no operator decision (trusted
            set-ups only; recorded in the audit log).
        cameras: cameras the agents capture (``None``: every camera the backend has).
        scorer: an evaluation's success check, asked during executions (``None``: executions
            are not scored; a real robot has none).
    """

    def __init__(
        self,
        backend: RobotBackend,
        *,
        audit: AuditLog,
        approver: Approver | None = None,
        planner: Planner | None = None,
        detector: Detector | None = None,
        gated: bool = True,
        cameras: Sequence[str] | None = None,
        scorer: Scorer | None = None,
    ) -> None:
        if not isinstance(audit, AuditLog):
            raise InvalidInputError("The operator core needs an AuditLog: every call is recorded.")
        if approver is not None and not callable(approver):
            raise InvalidInputError("approver must be a callable taking a Plan, or None.")
        if not isinstance(gated, bool):
            raise InvalidInputError("gated must be True or False.")
        self.audit = audit
        self.gated = gated
        self.lease = ControlLease()
        self.plans = PlanBook()
        self._approver = approver
        self._planner = planner or Planner()
        self._detector = detector
        self._cameras = tuple(cameras) if cameras is not None else None
        self.scorer = scorer
        self._robot = RobotThread(backend)
        self._stopped = threading.Event()  # the guard's flag: motion refused while it is set
        self._guarded = StopGuard(backend, self._stopped)
        self._tokens: set[threading.Event] = set()  # cancel tokens of work asked, not ended
        self._stopping = threading.Lock()  # a stop and the start of a piece of work
        self._approvals: dict[str, ApprovedPlan] = {}
        self._previews: dict[str, GroundedPlan] = {}
        self._shown: dict[str, GroundedPlan] = {}
        self._claims: set[ExecutionClaim] = set()
        self._lock = threading.Lock()  # every decision and claim of a plan, one at a time
        self._manual: ManualSession | None = None
        self._task: TaskInfo | None = None  # the task this core loaded last, if any
        audit.record(
            "operator.started",
            gated=gated,
            mode="gated" if gated else "UNGATED: plans and raw moves run without approval",
            approver=_callable_name(approver),
            protocol_version=self.call(lambda: backend.protocol_version),
        )

    # ------------------------------------------------------------------ the robot
    def call(self, fn: Callable[[], T]) -> T:
        """Run ``fn()`` on the robot thread and return its result (for read-only queries)."""
        return self._robot.call(fn)

    @property
    def backend(self) -> RobotBackend:
        """The backend as the core's agents drive it (it honours :meth:`stop`)."""
        return self._guarded

    def load_task(
        self, who: str, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Prepare (or describe) task ``name`` for controller ``who`` (moves no real arm)."""
        self.lease.claim(who)
        task = self._robot.call(
            lambda: self._guarded.load_task(name, seed=seed, variation=variation)
        )
        self._task = task
        self.audit.record(
            "task_loaded", who=who, name=task.name, variation=task.variation, seed=task.seed
        )
        return task

    @property
    def task(self) -> TaskInfo | None:
        """The task this core loaded last, or ``None`` before any (a real cell may need none)."""
        return self._task

    def scene_problem(self, plan: Plan) -> str | None:
        """Why ``plan`` cannot run in the task this core loaded (another task, or a variation
        whose colour, block count or destination is not the plan's), with the load that would
        fit; ``None`` when it can, or when no task was loaded. Moves nothing.

        The variation that fits is chosen as ``hammr run`` chooses it
        (:func:`hammr.pipeline.matching_variation`)."""
        task = self._task
        if task is None:
            return None
        if plan.task == task.name and variation_fits(task.parameters, plan):
            return None
        laid_out = ", ".join(f"{k}={v}" for k, v in task.parameters.items())
        shown = f"{task.name} variation {task.variation}" + (f" ({laid_out})" if laid_out else "")
        try:
            fits = self.call(lambda: matching_variation(self._guarded, plan))
        except InvalidInputError as exc:  # the robot has no variation this plan can run in
            return f"The loaded scene is {shown}, and {exc}"
        load = f"load_task('{plan.task}'" + ("" if fits is None else f", variation={fits}") + ")"
        wants = ", ".join(f"{k}={v}" for k, v in plan_wants(plan).items())
        asks = f"a {plan.task} plan" + (f" with {wants}" if wants else "")
        return (
            f"The loaded scene is {shown}; this is {asks}. Call {load} first, or change the "
            "command."
        )

    def observe(self, camera: str) -> Observation:
        """One camera frame (moves nothing); BackendError when the backend's frame is
        malformed (:mod:`hammr.backend_checks`)."""
        return self._robot.call(
            lambda: checked_observation(self._guarded.get_camera_observation(camera), camera)
        )

    def observe_all(self) -> tuple[Observation, ...]:
        """A frame from every camera the agents use (moves nothing); BackendError when one
        is malformed."""

        def capture() -> tuple[Observation, ...]:
            names = self._cameras or self._guarded.cameras()
            return tuple(
                checked_observation(self._guarded.get_camera_observation(c), c) for c in names
            )

        return self._robot.call(capture)

    def detect(self, prompt: str) -> tuple[Object3D, ...]:
        """Every object matching each period-separated phrase of ``prompt``, fused over all
        cameras (base frame); PerceptionError when a phrase matches nothing."""
        from hammr.perception import detect_objects_3d
        from hammr.perception.phrases import parse_prompt

        phrases = [q.phrase for q in parse_prompt(prompt)]
        observations = self.observe_all()
        found: list[Object3D] = []
        for phrase in phrases:
            found.extend(detect_objects_3d(observations, phrase, detector=self._detector))
        return tuple(found)

    def state(self) -> RobotState:
        """The robot's measured state; BackendError when the backend's answer is malformed."""
        return self._robot.call(lambda: checked_state(self._guarded.get_state()))

    def stop(self, who: str) -> None:
        """Halt the arm at once and cut short every execution, move and gripper action asked
        for so far, running or queued (never refused)."""
        self._cancel_all()
        self._robot.stop()
        self.audit.record("stop", who=who)

    def _cancel_all(self) -> None:
        """Set the cancel token of every piece of work asked for and not ended, and the
        guard's flag (motion refused until work whose own token is not set starts)."""
        with self._stopping:
            for token in self._tokens:
                token.set()
            self._stopped.set()

    def _token(self) -> threading.Event:
        """A cancel token for one piece of work asked for now; :meth:`stop` sets it until
        :meth:`_ended` is called with it."""
        token = threading.Event()
        with self._stopping:
            self._tokens.add(token)
        return token

    def _begin(self, token: threading.Event) -> None:
        """On the robot thread, as a piece of work starts: the guard's flag becomes the work's
        own token (set when it was stopped while it waited: the guard refuses its motion; not
        set: a stop of earlier work no longer holds it back)."""
        with self._stopping:
            if token.is_set():
                self._stopped.set()
            else:
                self._stopped.clear()

    def _ended(self, token: threading.Event) -> None:
        """The work of ``token`` ended: later stops no longer concern it."""
        with self._stopping:
            self._tokens.discard(token)

    # --------------------------------------------------------------------- plans
    def propose(self, who: str, command: str, *, match_scene: bool = False) -> PlanRecord:
        """Plan ``command`` (moves nothing); the plan awaits the operator's decision.

        Args:
            match_scene: refuse a plan the loaded task cannot run (:meth:`scene_problem`),
                before it is recorded: for a client that works in the scene it loaded (MCP).
                A console that lays out each plan's scene itself leaves it ``False``.

        Raises:
            InvalidInputError: no command, or (``match_scene``) the loaded scene does not fit
                the plan; nothing is recorded.
        """
        if not isinstance(command, str) or not command.strip():
            raise InvalidInputError("command must be an instruction in words.")
        plan = self._planner.plan(command)
        problem = self.scene_problem(plan) if match_scene else None
        if problem is not None:
            raise InvalidInputError(f"{problem} Nothing was planned.")
        record = self.plans.add(plan, who)
        self.audit.record("plan", who=who, digest=plan.digest, version=plan.version, plan=plan)
        return record

    def edit(self, who: str, digest: str, text: str) -> PlanRecord:
        """A new plan from plan ``digest`` edited by ``text``; it needs its own decision."""
        if not isinstance(text, str) or not text.strip():
            raise InvalidInputError("text must be the edit request in words.")
        before = self.plans.get(digest)
        edited = self._planner.edit(before.plan, text)
        record = self.plans.add(edited, who, parent=before.plan.digest)
        self.audit.record(
            "edit",
            who=who,
            from_digest=before.plan.digest,
            to_digest=edited.digest,
            version=edited.version,
            text=text,
            changes=list(edited.history[-1].changes) if edited.history else [],
            plan=edited,
        )
        return record

    def pending(self) -> tuple[PlanRecord, ...]:
        """Plans awaiting the operator's decision, oldest first."""
        return tuple(r for r in self.plans.records() if r.status == "awaiting_approval")

    def preview(self, digest: str) -> GroundedPlan:
        """Plan ``digest`` grounded in the scene as it is now (sensing and perceiving move
        nothing): what the operator looks at before deciding. Approving after a preview
        approves that grounded plan; the execution must still match it.

        Raises:
            PerceptionError: an object of the plan is not in the scene.
        """
        record = self.plans.get(digest)

        def look() -> GroundedPlan:
            names = self._cameras or self._guarded.cameras()
            observations = [self._guarded.get_camera_observation(c) for c in names]
            return preview(self._guarded, record.plan, observations, detector=self._detector)

        grounded = self._robot.call(look)
        with self._lock:
            self._previews[record.plan.digest] = grounded
        self.audit.record("preview", digest=record.plan.digest, grounded_digest=grounded.digest)
        return grounded

    # ------------------------------------------------- the operator's decisions
    def approve(
        self, digest: str, approver: str, *, grounded_digest: str | None = None
    ) -> ApprovedPlan:
        """The operator approves exactly plan ``digest`` (a console's act, never a client's)
        and, when the plan was previewed, exactly the grounded plan ``grounded_digest`` the
        operator saw.

        The approval is bound to what the approver saw: it is refused when the preview this
        core holds now is not the one named (someone previewed the plan again since, perhaps
        in another scene), and when a preview exists but none is named (approving the plain
        plan is for a plan nobody previewed). A plan is decided once: of two approvals (or an
        approval and a rejection) of one proposal, racing or not, one is taken and the other
        refused.

        Raises:
            InvalidInputError: no such plan, or no approver name, or a malformed digest.
            PlanStateError: the plan is already approved, executing or executed.
            ApprovalError: the plan was rejected, or the preview held is not the one named.
        """
        if not isinstance(approver, str) or not approver.strip():
            raise InvalidInputError("An approval must name the operator who gives it.")
        name = limits.name(approver)
        if grounded_digest is not None:
            grounded_digest = limits.digest(grounded_digest, "grounded_digest")
        with self._lock:  # the check, the seal and the move to "approved": one step
            record = self.plans.expect(digest, ("awaiting_approval",), "approve")
            plan = record.plan
            shown = self._previews.get(plan.digest)
            _check_seen(plan, shown, grounded_digest)
            approved = request_approval(plan, lambda p: Decision.approve(name), audit=self.audit)
            self.plans.transition(
                plan.digest,
                "approved",
                expect=("awaiting_approval",),
                approver=approved.approver,
                reason=None,
                doing="approve",
            )
            self._approvals[plan.digest] = approved
            if shown is not None:
                self._shown[plan.digest] = shown
            else:
                self._shown.pop(plan.digest, None)
        if shown is not None:
            self.audit.record("approved_grounded", digest=plan.digest, grounded_digest=shown.digest)
        return approved

    def reject(self, digest: str, reason: str, approver: str) -> None:
        """The operator rejects plan ``digest``; it never executes.

        Raises:
            InvalidInputError: no such plan, or no reason or approver name.
            PlanStateError: the plan is already approved, executing or executed.
            ApprovalError: the plan was already rejected.
        """
        digest = self.plans.get(digest).plan.digest  # InvalidInputError for an unknown one
        decision = Decision.reject(limits.reason(reason), limits.name(approver))
        with self._lock:  # the check, the record and the move to "rejected": one step
            record = self.plans.expect(digest, ("awaiting_approval",), "reject")
            self.audit.record(
                "decision",
                digest=digest,
                version=record.plan.version,
                kind="reject",
                approver=decision.approver,
                reason=decision.reason,
            )
            self.plans.transition(
                digest,
                "rejected",
                expect=("awaiting_approval",),
                approver=decision.approver,
                reason=decision.reason,
                doing="reject",
            )
            self._approvals.pop(digest, None)
            self._shown.pop(digest, None)

    def _approver_for(self, record: PlanRecord) -> Approver:
        """Who decides at the gate when ``record`` is executed now, taking the operator's
        approval out of the core (it is used by this execution only); refuses if nobody may.
        Call with ``self._lock`` held."""
        digest = record.plan.digest
        if record.status not in ("awaiting_approval", "approved"):
            raise refusal(record, "execute")
        approved = self._approvals.pop(digest, None) if record.status == "approved" else None
        shown = self._shown.pop(digest, None) if approved is not None else None
        if not self.gated:
            return _Given(UNGATED_APPROVER, digest, None)
        if approved is not None:
            return _Given(approved.approver, digest, shown)
        if self._approver is None:
            raise refusal(replace(record, status="awaiting_approval"), "execute")
        return self._approver

    # ------------------------------------------------------------------ execution
    def claim_execution(self, who: str, digest: str) -> ExecutionClaim:
        """Take plan ``digest`` for one execution by controller ``who``, in one atomic step:
        its status becomes ``executing`` and the operator's approval (or, without one, the
        operator's callback) is bound to this claim. Run it with :meth:`execute_claimed`.

        Raises:
            ApprovalError: without the operator's approval (or callback), or the plan was
                rejected; PlanStateError when it is executing or was executed (an approval is
                used once). Nothing moves.
            ControlError: another controller holds the robot.
            InvalidInputError: the task this core loaded cannot run the plan
                (:meth:`scene_problem`); the approval still holds.
        """
        problem = self.scene_problem(self.plans.get(digest).plan)  # unknown: InvalidInputError
        if problem is not None:  # before the lease and the approval are touched
            raise InvalidInputError(f"{problem} Nothing moved; the approval still holds.")
        self.lease.claim(who)
        with self._lock:
            record = self.plans.get(digest)
            approver = self._approver_for(record)
            self.plans.transition(
                record.plan.digest,
                "executing",
                expect=(record.status,),
                approver=approver.name if isinstance(approver, _Given) else None,
                reason=None,
                doing="execute",
            )
            # A stop from here on cuts this execution short, even one given before it starts.
            claim = ExecutionClaim(who, record.plan, approver, self._token())
            self._claims.add(claim)
        return claim

    def execute(self, who: str, digest: str) -> EpisodeResult:
        """Run plan ``digest`` with the core's own agents, if the operator approves it.

        In the scene as it is (load a task first): sense and perceive, ground the plan, have
        the gate seal it (an earlier approval of this digest, matched against the grounded
        plan previewed then; or the operator's callback, shown the grounded plan, which may
        edit it: what runs is then the version it approved, reported in the result), and move;
        :meth:`stop` cuts it short. Raises ApprovalError (nothing moves) without the
        operator's approval, PlanStateError when it is executing or was executed already,
        ControlError when another controller holds the robot.

        The approval is used by this execution however it ends: executing the plan again
        needs a new decision.
        """
        return self.execute_claimed(self.claim_execution(who, digest))

    def execute_claimed(self, claim: ExecutionClaim) -> EpisodeResult:
        """Run the execution ``claim`` (from :meth:`claim_execution`); a claim runs once.

        Raises:
            PlanStateError: the claim already ran (or is not this core's).
        """
        with self._lock:
            if claim not in self._claims:
                raise PlanStateError(
                    f"This execution of plan {claim.plan.digest[:12]} already ran (a claim runs "
                    "once); propose the plan again for a new decision. Nothing moved."
                )
            self._claims.discard(claim)
        plan = claim.plan
        self.audit.record("execute", who=claim.who, digest=plan.digest)

        def execution() -> EpisodeResult:
            self._begin(claim.cancel)
            return run(
                plan,
                approve=claim.approver,
                backend=self._guarded,
                scorer=self.scorer,
                planner=self._planner,
                detector=self._detector,
                audit=self.audit,
                load_task=False,
                cameras=self._cameras,
                cancel=claim.cancel,
            )

        try:
            result = self._robot.call(execution)
        except ApprovalError as exc:
            self._settle(plan.digest, "rejected", approver="operator", reason=str(exc))
            raise
        except BaseException:
            self._settle(plan.digest, "awaiting_approval")
            raise
        finally:
            self._ended(claim.cancel)
        if result.approved is None:  # the scene was not understood: the approval is used
            self._settle(plan.digest, "awaiting_approval")
            return result
        ran = result.plan
        if ran.digest != plan.digest:  # the operator edited it at the gate
            self.plans.add(ran, f"operator ({result.approved.approver})", parent=plan.digest)
            self._settle(plan.digest, "awaiting_approval")
            with self._lock:
                if self.plans.get(ran.digest).status != "executing":  # not run elsewhere now
                    self._approvals.pop(ran.digest, None)
                    self._shown.pop(ran.digest, None)
                    self.plans.transition(
                        ran.digest,
                        "executed",
                        expect=("awaiting_approval", "approved", "rejected", "executed"),
                        approver=result.approved.approver,
                        reason=None,
                        doing="execute",
                    )
            return result
        self._settle(plan.digest, "executed", approver=result.approved.approver)
        return result

    def _settle(
        self,
        digest: str,
        status: PlanStatus,
        *,
        approver: str | None = None,
        reason: str | None = None,
    ) -> None:
        """What became of a plan this core was executing (only an execution moves a plan out
        of ``executing``)."""
        self.plans.transition(
            digest, status, expect=("executing",), approver=approver, reason=reason, doing="end"
        )

    # -------------------------------------------------------------- manual control
    @property
    def manual_session(self) -> ManualSession | None:
        """The open manual session, ``None`` when there is none (or it expired)."""
        session = self._manual
        return None if session is None or session.expired else session

    def open_manual_session(
        self,
        bounds: Bounds,
        speed_cap: float,
        approver: str,
        *,
        holder: str | None = None,
        duration: float | None = None,
    ) -> ManualSession:
        """The operator allows raw moves inside ``bounds`` at up to ``speed_cap`` m/s."""
        session = ManualSession.open(bounds, speed_cap, approver, holder=holder, duration=duration)
        self._manual = session
        self.audit.record("manual_session.opened", **session.to_dict())
        return session

    def checked_yaw(self, yaw: object, capabilities: Capabilities | None = None) -> float | None:
        """``yaw`` (rad) as a caller may send it: ``None``, or a finite number inside the
        robot's yaw range (``[-pi, pi]`` where the robot states none); InvalidInputError
        otherwise."""
        if yaw is None:
            return None
        if capabilities is None:
            capabilities = self.call(lambda: self._guarded.capabilities)
        return limits.yaw(yaw, "yaw", capabilities.yaw_range)

    def close_manual_session(self, who: str) -> None:
        """End the manual session (raw moves are refused again)."""
        self._manual = None
        self.audit.record("manual_session.closed", who=who)

    def _manual_for(self, who: str) -> ManualSession | None:
        if not self.gated:
            return None
        session = self.manual_session
        if session is None:
            raise ApprovalError(
                "Raw moves and gripper actions need a manual session the operator opened at the "
                "server (bounds and a speed cap); there is none. Propose a plan and have it "
                "approved, or ask the operator for a manual session. Nothing moved."
            )
        session.check_holder(who)
        return session

    def move(
        self,
        who: str,
        position: NDArray[np.float64] | Sequence[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """A raw move of controller ``who``, inside the operator's manual session.

        ``speed`` (m/s) must lie in [:data:`~hammr.operator.limits.MIN_SPEED`, the robot's
        ``max_speed``] and ``yaw`` (rad) in the robot's yaw range (``[-pi, pi]`` where it
        states none): anything else is refused before the robot is asked to move. A stop given
        from the moment the move is asked cuts it short, even while it waits its turn.
        """
        self.lease.claim(who)
        goal = np.asarray(position, dtype=float)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise InvalidInputError(f"position must be three finite numbers (m), got {position!r}.")
        token = self._token()
        try:
            capabilities = self.call(lambda: self._guarded.capabilities)
            if speed is not None:
                speed = limits.speed(speed, "speed", capabilities.max_speed)
            yaw = self.checked_yaw(yaw, capabilities)
            session = self._manual_for(who)
            used = speed
            if session is not None:
                requested = speed if speed is not None else capabilities.default_speed
                used = session.check(who, goal, float(requested))

            def moving() -> MoveResult:
                self._begin(token)  # a stop given while it waited: the guard refuses it
                return self._guarded.move_to_position(goal, yaw=yaw, speed=used, approach=approach)

            result = self._robot.call(moving)
        finally:
            self._ended(token)
        self.audit.record(
            "manual.move",
            who=who,
            goal=goal,
            yaw=yaw,
            speed=used,
            success=result.success,
            position=result.position,
            reason=result.reason,
            stopped=result.stopped,
        )
        return result

    def gripper(self, who: str, action: str) -> GripperResult:
        """A raw gripper action of controller ``who``, inside the operator's manual session."""
        self.lease.claim(who)
        if not isinstance(action, str) or action not in GRIPPER_ACTIONS:
            raise InvalidInputError(
                f"Gripper action must be exactly 'open' or 'close', got {action!r}."
            )
        token = self._token()

        def gripping() -> GripperResult:
            self._begin(token)  # a stop given while it waited: the guard refuses it
            return self._guarded.control_gripper(action)

        try:
            self._manual_for(who)
            result = self._robot.call(gripping)
        finally:
            self._ended(token)
        self.audit.record(
            "manual.gripper",
            who=who,
            action=action,
            opening=result.opening,
            holding=result.holding,
        )
        return result

    # ---------------------------------------------------------------------- end
    def close(self) -> None:
        """Stop the arm, finish queued calls, close the backend (its ``close()``, when it has
        one, run on the robot thread) and end the robot thread. Work asked for and not ended
        (queued executions, raw moves) is cut short as by :meth:`stop`."""
        self._cancel_all()
        self._robot.stop()
        self._robot.close()
        self.audit.record("operator.closed")


@dataclass(frozen=True, eq=False)
class ExecutionClaim:
    """One execution of a plan, claimed from the operator core (:meth:`Operator.claim_execution`)
    and run once (:meth:`Operator.execute_claimed`).

    Attributes:
        who: the controller that executes it.
        plan: the plan claimed.
        approver: who decides at the gate: the operator's approval given earlier, the
            operator's callback, or the ungated core.
        cancel: this execution's own cancel token, set by every :meth:`Operator.stop` from
            the claim until the execution ends (a stop given while it waits cuts it short
            before it moves).
    """

    who: str
    plan: Plan
    approver: Approver
    cancel: threading.Event = field(default_factory=threading.Event, repr=False)

    @property
    def approved_by(self) -> str | None:
        """The operator (or the ungated core) whose decision this execution carries out, when
        it was made before the execution; ``None`` when the operator's callback decides."""
        return self.approver.name if isinstance(self.approver, _Given) else None


class _Given:
    """The gate's approver for a decision the operator already made (or an ungated core).

    It approves exactly plan ``digest``; when the operator had seen a grounded plan, the plan
    grounded now must match it within its tolerance, or it rejects (look and approve again).
    """

    def __init__(self, name: str, digest: str, shown: GroundedPlan | None) -> None:
        self.name = name
        self._digest = digest
        self._shown = shown

    def __call__(self, plan: Plan) -> Decision:
        if plan.digest != self._digest:
            return Decision.reject(
                f"the operator approved plan {self._digest[:12]}, not {plan.digest[:12]}",
                self.name,
            )
        return Decision.approve(self.name)

    def review_grounded(self, plan: Plan, grounded: GroundedPlan) -> Decision:
        decision = self(plan)
        if decision.kind != "approve" or self._shown is None:
            return decision
        changed = differences(self._shown, grounded)
        if changed:
            return Decision.reject(
                "the scene no longer matches the grounded plan the operator approved ("
                + "; ".join(changed)
                + "); preview it again and ask for a new approval",
                self.name,
            )
        return decision


def _check_seen(plan: Plan, held: GroundedPlan | None, named: str | None) -> None:
    """ApprovalError unless the approver named exactly the preview ``held`` now of ``plan``
    (or, with no preview held, named none)."""
    if held is None:
        if named is None:
            return
        raise ApprovalError(
            f"Plan {plan.digest[:12]} has no preview here now, so grounded plan {named[:12]} "
            "cannot be approved; preview the plan again and approve what you see. Nothing was "
            "approved."
        )
    if named is None:
        raise ApprovalError(
            f"Plan {plan.digest[:12]} was previewed; preview it yourself and approve the "
            "grounded plan you saw, naming its grounded digest. Nothing was approved."
        )
    if named != held.digest:
        raise ApprovalError(
            f"The preview of plan {plan.digest[:12]} held now is not grounded plan "
            f"{named[:12]} that you saw (it was previewed again since, and the scene may have "
            "changed); preview it again and approve what you see. Nothing was approved."
        )


def _callable_name(fn: object) -> str | None:
    if fn is None:
        return None
    name = getattr(fn, "name", None) or getattr(fn, "__qualname__", None)
    return str(name) if name else type(fn).__name__
