"""What every part of the MotionAgent shares: its construction, the drive (its one way to the
robot's motion, state and stop), audit records and action callbacks.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.drive import _Drive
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
        self._drive = _Drive(self._backend)  # the one way to the robot's motion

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
        return self._drive.stop()

    def _state(self) -> RobotState:
        """The robot's measured state, checked (a malformed one is a fault)."""
        return self._drive.state()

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
