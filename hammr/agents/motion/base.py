"""What every part of the MotionAgent shares: its construction, the backend's state, stop,
cancel checks, audit records and action callbacks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.faults import _Fault, _Interrupted
from hammr.agents.motion.results import ActionRecord, StepOutcome
from hammr.agents.motion.state import _Run
from hammr.agents.perception import SceneEstimate
from hammr.audit import AuditLog
from hammr.backend import Capabilities, GripperResult, MoveResult, RobotBackend, RobotState
from hammr.backend_compat import adapt
from hammr.errors import InvalidInputError
from hammr.plan import Category, Plan, Primitive, Step


class _AgentBase:
    """The MotionAgent's construction and the helpers every part of it uses."""

    def __init__(
        self,
        backend: RobotBackend,
        *,
        audit: AuditLog | None = None,
        speed: float | None = None,
        slow_speed: float = 0.15,
        relocate: Callable[[Plan, SceneEstimate], SceneEstimate] | None = None,
        after_action: Callable[[ActionRecord], object] | None = None,
        on_step: Callable[[Step, StepOutcome | None], object] | None = None,
    ) -> None:
        if not (isinstance(slow_speed, (int, float)) and 0.0 < slow_speed <= 1.0):
            raise InvalidInputError("slow_speed must be a speed in (0, 1] m/s.")
        self._backend = adapt(backend, audit=audit)
        self._audit = audit
        self._speed = speed
        self._slow = float(slow_speed)
        self._hand = backend.gripper
        self._capabilities = backend.capabilities
        self._tip = float(self._hand.tip_offset)
        self._relocate = relocate
        self._after_action = after_action
        self._on_step = on_step

    def _resolved(self, speed: float | None) -> float:
        """The tool speed a move will be commanded with, m/s."""
        if speed is not None:
            return float(speed)
        if self._speed is not None:
            return float(self._speed)
        caps = getattr(self._backend, "capabilities", None)
        return float(
            caps.default_speed if isinstance(caps, Capabilities) else Capabilities().default_speed
        )

    @staticmethod
    def _failed(step: Step, detail: str) -> StepOutcome:
        return StepOutcome(step.index, step.primitive, step.target, False, detail)

    def _stop(self) -> str | None:
        """Ask the backend to hold where it is; what went wrong, or ``None``."""
        stop = getattr(self._backend, "stop", None)
        if not callable(stop):
            return "the backend has no stop()"
        try:
            stop()
        except Exception as exc:  # recorded, never raised: the halt is already under way
            return f"{type(exc).__name__}: {exc}"
        return None

    def _checkpoint(self, run: _Run) -> None:
        if run.cancel is not None and run.cancel.is_set():
            raise _Interrupted

    def _state(self) -> RobotState:
        state = self._backend.get_state()
        if not isinstance(state, RobotState):
            raise _Fault(f"get_state returned {type(state).__name__}, not a RobotState.")
        position = np.asarray(state.tool_position, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise _Fault(f"get_state reported the tool at {state.tool_position!r}, not a position.")
        if not math.isfinite(float(state.tool_yaw)):
            raise _Fault(f"get_state reported a tool yaw of {state.tool_yaw!r}.")
        return state

    def _here(self, run: _Run) -> NDArray[np.float64]:
        if run.virtual is not None:
            return np.array(run.virtual, dtype=float)
        return np.array(self._state().tool_position, dtype=float)

    @staticmethod
    def _previous(run: _Run, step: Step) -> Primitive | None:
        previous = [s for s in run.plan.steps if s.index < step.index]
        return previous[-1].primitive if previous else None

    def _after_descent(self, run: _Run, step: Step) -> bool:
        previous = [s for s in run.plan.steps if s.index < step.index]
        return bool(previous) and previous[-1].primitive is Primitive.DESCEND_TO_GRASP

    def _stacks_down(self, run: _Run, step: Step) -> bool:
        """Whether opening the gripper at ``step`` lets a block go onto a stack."""
        return run.plan.category is Category.STACK and self._previous(run, step) is Primitive.PLACE

    def _acted(self, step: Step, result: MoveResult | GripperResult) -> None:
        if self._after_action is not None:
            if isinstance(result, MoveResult):  # a copy: the callback holds nothing of ours
                result = dataclasses.replace(result, position=np.array(result.position))
            self._after_action(ActionRecord(step.index, step.primitive, result))

    def _log(self, event: str, **data: Any) -> None:
        if self._audit is not None:
            self._audit.record(event, **data)
