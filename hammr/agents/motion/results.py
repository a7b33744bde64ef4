"""What an execution reports: the outcome of each step, each robot action, the whole run.

Positions are in the robot base frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from hammr.agents.approach import ApproachChoice
from hammr.backend import GripperResult, MoveResult
from hammr.plan import Primitive

if TYPE_CHECKING:
    from hammr.agents.perception import SceneEstimate


class CancelToken(Protocol):
    """Anything with ``is_set()`` (a :class:`threading.Event`): set it to stop the arm."""

    def is_set(self) -> bool: ...


HaltCause = Literal["failed_step", "fault", "interrupted", "off_plan", "approval"]


@dataclass(frozen=True, eq=False)
class StepOutcome:
    """What one step did.

    Attributes:
        index: the step's index in the plan.
        primitive: the step's primitive.
        target: the step's symbolic target, or ``None``.
        success: whether the step achieved what it should.
        detail: a sentence on what happened (the reason when it failed).
        commanded: ``(3,)`` last commanded tool position (base frame, m), or ``None``.
        reached: ``(3,)`` measured tool position afterwards (base frame, m), or ``None``.
        sim_time: robot seconds the step took.
        approach: how the tool came at the object and why (an approach step), or ``None``.
    """

    index: int
    primitive: Primitive
    target: str | None
    success: bool
    detail: str
    commanded: NDArray[np.float64] | None = None
    reached: NDArray[np.float64] | None = None
    sim_time: float = 0.0
    approach: ApproachChoice | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data for logs."""
        return {
            "index": self.index,
            "primitive": self.primitive.value,
            "target": self.target,
            "success": self.success,
            "detail": self.detail,
            "commanded": None if self.commanded is None else _round(self.commanded),
            "reached": None if self.reached is None else _round(self.reached),
            "sim_time": round(self.sim_time, 4),
            "approach": None if self.approach is None else self.approach.to_dict(),
        }


@dataclass(frozen=True, eq=False)
class ActionRecord:
    """One robot action the agent carried out, as passed to ``after_action``.

    Attributes:
        step: index of the plan step it belongs to.
        primitive: that step's primitive.
        result: the backend's measured result of the action (a move or a gripper action).
    """

    step: int
    primitive: Primitive
    result: MoveResult | GripperResult


@dataclass(frozen=True, eq=False)
class ExecutionResult:
    """Outcome of executing a plan.

    Attributes:
        digest: digest of the plan that was executed.
        outcomes: one entry per step carried out, in order (the failed one last).
        success: every step succeeded (the plan executed; whether the task is solved is a
            scorer's judgement, see ``hammr.pipeline.EpisodeResult``).
        failed_step: index of the step that failed, or ``None``.
        error: why it failed, or ``None``.
        sim_time: robot seconds spent moving; ``wall_time``: wall seconds.
        halted_by: why execution stopped early: ``"failed_step"`` (a step did not achieve what
            it should), ``"fault"`` (the backend raised or returned something malformed),
            ``"interrupted"`` (cancel token or Ctrl-C), ``"off_plan"`` (the scene or a goal left
            the sealed grounded plan's tolerance), ``"approval"`` (the seal no longer held); or
            ``None`` when every step ran.
        scene: what the agent's own look before its first motion located (base frame, m),
            the scene its steps began in; ``None`` when that look located nothing (or for a
            recovery, which does not look).
        interrupted: ``halted_by == "interrupted"``.
    """

    digest: str
    outcomes: tuple[StepOutcome, ...]
    success: bool
    failed_step: int | None = None
    error: str | None = None
    sim_time: float = 0.0
    wall_time: float = 0.0
    halted_by: HaltCause | None = None
    scene: SceneEstimate | None = None

    @property
    def interrupted(self) -> bool:
        """Execution was stopped by a cancel token or Ctrl-C."""
        return self.halted_by == "interrupted"

    @classmethod
    def of(
        cls,
        digest: str,
        outcomes: list[StepOutcome],
        *,
        sim_time: float,
        wall_time: float,
        halted_by: HaltCause | None,
        scene: SceneEstimate | None = None,
    ) -> ExecutionResult:
        """The result of the steps carried out (``outcomes``, a failed one last), begun in
        ``scene``."""
        failed = outcomes[-1] if outcomes and not outcomes[-1].success else None
        return cls(
            digest=digest,
            outcomes=tuple(outcomes),
            success=failed is None,
            failed_step=None if failed is None else failed.index,
            error=None if failed is None else failed.detail,
            sim_time=sim_time,
            wall_time=wall_time,
            halted_by=halted_by,
            scene=scene,
        )


def _round(v: NDArray[np.float64]) -> list[float]:
    return [round(float(x), 4) for x in v]


def _fmt(v: NDArray[np.float64]) -> str:
    return "(" + ", ".join(f"{float(x):.3f}" for x in v) + ") m"
