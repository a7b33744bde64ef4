"""The drive: the only way the motion agent reaches the robot's motion.

Every move and gripper action of :class:`~hammr.agents.MotionAgent` goes through one
:class:`_Drive`, which, before it calls the backend,

* demands a live **lease** for the run it is given: one that ``execute()`` takes for an
  :class:`~hammr.approval.ApprovedPlan`'s sealed snapshot (``recover()`` for an
  :class:`~hammr.approval.ApprovedRecovery`) and gives back when it ends. The lease re-checks the
  seal, names the one step being executed (set by ``execute()`` / ``recover()`` only), and
  permits only that step, exactly as sealed (a recovery's waypoint exactly as approved). A run
  built by hand, a run whose execution has ended, a step out of turn or a plan swapped into the
  run raise :class:`~hammr.errors.ApprovalError` and nothing moves;
* reads the cancel token, and watches it while the call runs (:mod:`.watch`): once it is set,
  ``backend.stop()`` is called from the watcher's thread and the call counts as stopped;
* reads the robot's stated ``position_tolerance`` before each move (one it may not state, see
  :data:`hammr.backend_checks.MAX_POSITION_TOLERANCE`, is a fault and nothing moves);
* after a move that ended at rest, measures the tool (``get_state()``) and holds the result to
  the arrival rule (:mod:`.arrival`): its position, and its yaw where one was commanded to a
  wrist that turns; after a gripper action, holds its result to the measured gap and holding;
* keeps the robot time of an action cut short: a stopped move's own ``sim_time``, or, where a
  stop or Ctrl-C left no result, the robot's clock (``RobotState.time``) read before and after.

Reading the robot's state and ``stop()`` need no lease: they move nothing. In one Python process
this stops mistakes and careless code, not hostile code (docs/approval.md says why).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.arrival import arrived, gripped, tolerance_of, yaw_arrived
from hammr.agents.motion.faults import _Fault, _gripper_result, _Interrupted, _move_result
from hammr.agents.motion.watch import CancelWatch
from hammr.approval import ApprovedRecovery, SealedPlan, require_recovery
from hammr.backend import GripperResult, MoveResult, RobotBackend, RobotState
from hammr.errors import ApprovalError
from hammr.plan import Plan, Primitive, Step

if TYPE_CHECKING:
    from collections.abc import Callable

    from hammr.agents.motion.state import _Run

_NOT_LIVE = (
    "This motion belongs to no execution in progress: the arm moves only inside "
    "MotionAgent.execute() of an approved plan, or recover() of an approved recovery. "
    "Nothing moved."
)
_GRIPPER = {Primitive.OPEN_GRIPPER: "open", Primitive.CLOSE_GRIPPER: "close"}


@dataclass(frozen=True)
class _Action:
    """One action a lease permits: its step, and for a recovery the approved waypoint
    (base frame, m); ``None`` where the goal is reckoned while executing."""

    step: Step
    goal: tuple[float, float, float] | None = None


class _Lease:
    """One execution's permission to move: the seal it re-checks before every robot call, the
    actions it permits, and the one being executed now."""

    def __init__(self, run: _Run, check: Callable[[], None], actions: tuple[_Action, ...]):
        self.run = run
        self._check = check
        self.actions = actions
        self._by_index = {a.step.index: a for a in actions}
        self._current: int | None = None
        self._thread: int | None = None  # the thread executing the current action
        self._live = True

    @contextmanager
    def at(self, index: int) -> Iterator[None]:
        """Permit the action ``index`` (and only it) while the block runs."""
        if not self._live or index not in self._by_index or self._current is not None:
            raise ApprovalError(f"Step {index} cannot start now; nothing moves.")
        self._current, self._thread = index, threading.get_ident()
        try:
            yield
        finally:
            self._current = self._thread = None

    def end(self) -> None:
        """Permit nothing more, ever."""
        self._live = False
        self._current = self._thread = None

    def permit(self, step: Step, goal: NDArray[np.float64] | None) -> None:
        """Raise ApprovalError unless ``step`` (towards ``goal``) is the sealed action being
        executed now, under a seal that still holds."""
        if not self._live:
            raise ApprovalError(_NOT_LIVE)
        self._check()
        index = getattr(step, "index", None)
        if self._current is None or index != self._current:
            raise ApprovalError(
                f"Step {index} is not the step being executed"
                + ("" if self._current is None else f" (step {self._current})")
                + "; nothing moves."
            )
        if threading.get_ident() != self._thread:
            raise ApprovalError(
                f"Step {index} is being executed by another thread; nothing moves from this one."
            )
        action = self._by_index[self._current]
        if type(step) is not Step or step != action.step:
            raise ApprovalError(f"Step {index} is not the step that was approved; nothing moves.")
        if action.goal is not None:
            sealed = np.asarray(action.goal, dtype=float)
            if goal is None or not np.array_equal(np.asarray(goal, dtype=float), sealed):
                raise ApprovalError(
                    f"Step {index} would go elsewhere than the approved waypoint; nothing moves."
                )


class _Drive:
    """The motion agent's one way to the robot's motion (see the module's docstring).

    Args:
        backend: the robot (protocol version 2).
    """

    def __init__(self, backend: RobotBackend) -> None:
        self._backend = backend
        self._leases: dict[int, _Lease] = {}
        self._lock = threading.Lock()

    # -------------------------------------------------------------- leases
    @contextmanager
    def executing(self, sealed: SealedPlan, run: _Run) -> Iterator[_Lease]:
        """The lease of one execution of ``sealed`` in ``run``, given back when it ends."""
        if type(sealed) is not SealedPlan:
            raise ApprovalError("Execution needs the seal's own snapshot; nothing moves.")
        steps = sealed.plan().steps  # the lease's own copy, parsed from the sealed bytes

        def check() -> None:
            sealed.check()
            plan = run.plan
            if type(plan) is not Plan or plan.compute_digest() != sealed.digest:
                raise ApprovalError(
                    "The plan being executed is not the approved one; the arm stops here."
                )

        with self._lease(run, check, tuple(_Action(s) for s in steps)) as lease:
            yield lease

    @contextmanager
    def recovering(self, approved: ApprovedRecovery, run: _Run) -> Iterator[_Lease]:
        """The lease of one run of an approved recovery: its waypoints, then its opening of
        the gripper, each exactly as approved."""
        recovery = require_recovery(approved)

        def check() -> None:
            if require_recovery(approved).digest != recovery.digest:
                raise ApprovalError("The recovery no longer matches its approval; it stops here.")

        actions = [
            _Action(
                Step(
                    index=i,
                    primitive=Primitive.MOVE_TO,
                    justification=f"Waypoint {i} of the approved recovery.",
                ),
                waypoint,
            )
            for i, waypoint in enumerate(recovery.waypoints, start=1)
        ]
        if recovery.open_gripper:
            opening = Step(
                index=len(actions) + 1,
                primitive=Primitive.OPEN_GRIPPER,
                justification="Open the gripper above the safe place, as approved.",
            )
            actions.append(_Action(opening))
        with self._lease(run, check, tuple(actions)) as lease:
            yield lease

    @contextmanager
    def _lease(
        self, run: _Run, check: Callable[[], None], actions: tuple[_Action, ...]
    ) -> Iterator[_Lease]:
        lease = _Lease(run, check, actions)
        with self._lock:
            if id(run) in self._leases:
                raise ApprovalError("This run is being executed already; nothing more moves.")
            self._leases[id(run)] = lease
        try:
            yield lease
        finally:
            lease.end()
            with self._lock:
                if self._leases.get(id(run)) is lease:
                    del self._leases[id(run)]

    def permit(self, run: _Run, step: Step, goal: NDArray[np.float64] | None = None) -> None:
        """Raise ApprovalError unless ``run`` holds a live lease whose step being executed is
        ``step`` (towards ``goal``, for a recovery's sealed waypoint)."""
        with self._lock:
            lease = self._leases.get(id(run))
        if lease is None or lease.run is not run:
            raise ApprovalError(_NOT_LIVE)
        lease.permit(step, goal)

    # -------------------------------------------------------------- motion
    def move(
        self,
        run: _Run,
        step: Step,
        goal: NDArray[np.float64],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
        tolerance: float | None = None,
    ) -> MoveResult:
        """Move the tool to ``goal`` (base frame, m) for ``step``.

        Args:
            tolerance: how close to ``goal`` (m) the measured tool must be for a move that
                reports success; ``None``: the robot's ``capabilities.position_tolerance``.
                Either way no more than the sealed grounding's tolerance, when there is one
                (the person approved goals within it).

        Returns:
            The result, with the measured tool position and its measured distance to ``goal``
            where the move ended at rest; ``stopped`` when it was cut short (by the cancel
            token while it ran, too).

        Raises:
            ApprovalError: no live lease permits ``step`` (nothing moves).
            _Interrupted: the cancel token was set before the move, or Ctrl-C came during it
                (carrying the robot seconds it ran).
            _Fault: a tolerance the robot may not state (before moving), a malformed result,
                or one the measured position (or yaw, where one was commanded) contradicts.
        """
        target = np.array(goal, dtype=float)
        if step.primitive in _GRIPPER:
            raise ApprovalError(f"Step {step.index} is a gripper action; the arm does not move.")
        self.permit(run, step, target)
        self._checkpoint(run)
        caps = self._backend.capabilities
        limit = tolerance_of(
            getattr(caps, "position_tolerance", None) if tolerance is None else tolerance
        )  # before the move: a tolerance the robot may not state moves nothing
        if run.grounded is not None:
            limit = min(limit, float(run.grounded.tolerance))
        began = self._clock()  # for the robot time of a move cut short without a result
        with CancelWatch(run.cancel, self.stop) as watch:
            try:
                raw = self._backend.move_to_position(
                    target.copy(), yaw=yaw, speed=speed, approach=approach
                )
            except KeyboardInterrupt:  # Ctrl-C inside the driver: no result, but a clock
                raise _Interrupted(self._since(began)) from None
            except Exception:
                if watch.fired:  # the stop that cut it short made it fail
                    raise _Interrupted(self._since(began)) from None
                raise
        if watch.fired:
            try:
                result = _move_result(raw)
            except _Fault:
                raise _Interrupted(self._since(began)) from None
            return replace(result, success=False, stopped=True, reason="stopped: cancelled")
        result = _move_result(raw)
        if result.stopped:
            return result
        measured = self.state()
        if yaw is not None and getattr(caps, "yaw_range", None) is not None:
            yaw_arrived(result, float(measured.tool_yaw), float(yaw))
        return arrived(result, np.asarray(measured.tool_position), target, limit)

    def gripper(self, run: _Run, step: Step) -> GripperResult:
        """Carry out ``step``'s gripper action (``OPEN_GRIPPER`` or ``CLOSE_GRIPPER``).

        Raises:
            ApprovalError: no live lease permits ``step``, or it is no gripper action.
            _Interrupted: the cancel token was set before or during the action, or Ctrl-C came
                (carrying the robot seconds it ran).
            _Fault: a malformed result, or one the measured state contradicts (another
                action, ``holding`` not as measured, a gap off the measured one).
        """
        action = _GRIPPER.get(step.primitive)
        if action is None:
            raise ApprovalError(f"Step {step.index} is not a gripper action; nothing moves.")
        self.permit(run, step)
        self._checkpoint(run)
        began = self._clock()
        with CancelWatch(run.cancel, self.stop) as watch:
            try:
                raw = self._backend.control_gripper(action)
            except KeyboardInterrupt:  # the agent stops the arm and records it
                raise _Interrupted(self._since(began)) from None
            except Exception:
                if watch.fired:
                    raise _Interrupted(self._since(began)) from None
                raise
        if watch.fired:
            try:
                spent = _gripper_result(raw).sim_time
            except _Fault:
                spent = self._since(began)
            raise _Interrupted(spent)
        hand = self._backend.gripper
        return gripped(_gripper_result(raw), self.state(), action, hand.max_opening)

    # ------------------------------------------------- no lease: moves nothing
    def state(self) -> RobotState:
        """The robot's measured state, checked (a malformed one is a fault)."""
        state = self._backend.get_state()
        if not isinstance(state, RobotState):
            raise _Fault(f"get_state returned {type(state).__name__}, not a RobotState.")
        position = np.asarray(state.tool_position, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise _Fault(f"get_state reported the tool at {state.tool_position!r}, not a position.")
        if not math.isfinite(float(state.tool_yaw)):
            raise _Fault(f"get_state reported a tool yaw of {state.tool_yaw!r}.")
        return state

    def _clock(self) -> float | None:
        """The robot's clock (``RobotState.time``, s), or ``None`` when it cannot be read."""
        try:
            now = float(self._backend.get_state().time)
        except Exception:  # only the robot time of a stopped move depends on it
            return None
        return now if math.isfinite(now) else None

    def _since(self, began: float | None) -> float:
        """Robot seconds since ``began`` by the robot's clock (0.0 when it cannot say)."""
        now = self._clock()
        if began is None or now is None:
            return 0.0
        return max(0.0, now - began)

    def stop(self) -> str | None:
        """Ask the robot to hold where it is; what went wrong, or ``None``."""
        stop = getattr(self._backend, "stop", None)
        if not callable(stop):
            return "the backend has no stop()"
        try:
            stop()
        except Exception as exc:  # recorded, never raised: the halt is already under way
            return f"{type(exc).__name__}: {exc}"
        return None

    @staticmethod
    def _checkpoint(run: _Run) -> None:
        if run.cancel is not None and run.cancel.is_set():
            raise _Interrupted
