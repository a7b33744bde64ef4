"""What ``run()`` reports while it works: a stage or a plan step starting or finishing.

``run(..., progress=callback)`` calls ``callback(event)`` with a :class:`RunEvent` at each stage
boundary (planning, approval, sensing, perception, motion, and inside motion the Motion agent's
own look before its first motion) and as each plan step starts and ends. The command line
prints them; videos and Rerun recordings draw from them. A callback must not raise; what it
returns is ignored.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hammr.agents import SceneEstimate, StepOutcome
    from hammr.agents.motion.look import Look
    from hammr.agents.sensing import SensingResult
    from hammr.plan import Plan, Step

__all__ = ["EventKind", "ProgressCallback", "Reporter", "RunEvent", "format_event"]

log = logging.getLogger("hammr.pipeline")


class EventKind(str, Enum):
    """What happened."""

    STAGE_STARTED = "stage_started"
    STAGE_FINISHED = "stage_finished"
    STEP_STARTED = "step_started"
    STEP_FINISHED = "step_finished"


@dataclass(frozen=True, eq=False)
class RunEvent:
    """One progress report from ``run()``.

    Attributes:
        kind: what happened.
        stage: ``"planning"``, ``"approval"``, ``"sensing"``, ``"perception"``, ``"motion"``,
            or ``"look"``: the Motion agent's own look before its first motion, which starts
            and ends inside ``"motion"`` (captures every camera and perceives: its
            STAGE_FINISHED carries both ``sensed`` and ``scene``).
        elapsed: wall seconds since run() started.
        plan: the plan (the approved one from approval on), or ``None`` before planning ends.
        step: the step starting or finishing, or ``None`` for stage events.
        outcome: the step's measured result (STEP_FINISHED), or ``None``.
        sensed: what the cameras saw (``sensing`` or ``look`` STAGE_FINISHED), or ``None``
            (``sensing`` that only loaded the task, as in the ungrounded order).
        scene: the located objects (``perception`` or ``look`` STAGE_FINISHED), or ``None``.
        seconds: wall seconds the stage took (STAGE_FINISHED), or ``None``.
        detail: a short sentence for a person (e.g. why perception failed), or ``""``.
    """

    kind: EventKind
    stage: str
    elapsed: float
    plan: Plan | None = None
    step: Step | None = None
    outcome: StepOutcome | None = None
    sensed: SensingResult | None = None
    scene: SceneEstimate | None = None
    seconds: float | None = None
    detail: str = ""


ProgressCallback = Callable[[RunEvent], object]
"""What ``run(progress=...)`` takes."""


def format_event(event: RunEvent) -> str | None:
    """One line for a person, or ``None`` for events not worth a line."""
    k = event.kind
    if k is EventKind.STEP_STARTED and event.step is not None:
        step = event.step
        target = f" {step.target}" if step.target else ""
        return f"  ... {step.index:>2}. {step.primitive.value:<16}{target}"
    if k is EventKind.STEP_FINISHED and event.outcome is not None:
        o = event.outcome
        mark = "ok  " if o.success else "FAIL"
        return f"  {mark} {o.index:>2}. {o.primitive.value:<16} {o.detail} [{o.sim_time:.1f} s]"
    indent = "  " if event.stage == "look" else ""  # the look is part of motion
    if k is EventKind.STAGE_STARTED and event.stage in ("sensing", "perception", "motion", "look"):
        return f"{indent}{event.stage} ..."
    if k is EventKind.STAGE_FINISHED and event.stage in ("sensing", "perception", "look"):
        extra = f": {event.detail}" if event.detail else ""
        return f"{indent}{event.stage} done in {event.seconds or 0.0:.2f} s{extra}"
    return None


class Reporter:
    """Sends :class:`RunEvent` s to a callback and to the ``hammr.pipeline`` logger (INFO).

    Args:
        callback: the receiver, or ``None``.
        started: ``time.perf_counter()`` when the run started (for ``elapsed``).
    """

    def __init__(self, callback: ProgressCallback | None, started: float) -> None:
        self.callback = callback
        self.started = started
        self.plan: Plan | None = None

    def _send(self, event_kind: EventKind, stage: str, **values: Any) -> None:
        if self.callback is None and not log.isEnabledFor(logging.INFO):
            return
        values.setdefault("plan", self.plan)
        event = RunEvent(event_kind, stage, time.perf_counter() - self.started, **values)
        log.info("%s", format_event(event) or f"{stage} {event_kind.value}")
        if self.callback is not None:
            self.callback(event)

    def started_stage(self, stage: str, plan: Plan | None = None) -> None:
        """``stage`` starts (``plan``: the plan from now on, when it changed)."""
        self.plan = plan if plan is not None else self.plan
        self._send(EventKind.STAGE_STARTED, stage)

    def finished_stage(self, stage: str, seconds: float, **values: Any) -> None:
        """``stage`` ended after ``seconds``; ``values``: sensed, scene, plan, detail."""
        if values.get("plan") is not None:
            self.plan = values["plan"]
        self._send(EventKind.STAGE_FINISHED, stage, seconds=seconds, **values)

    def look(self, look: Look | None) -> None:
        """The Motion agent's own look starts (``None``) or ends (with what it saw)."""
        if look is None:
            self._send(EventKind.STAGE_STARTED, "look")
        else:
            self._send(
                EventKind.STAGE_FINISHED,
                "look",
                seconds=look.seconds,
                sensed=look.sensed,
                scene=look.scene,
                detail=look.error or "",
            )

    def step(self, step: Step, outcome: StepOutcome | None) -> None:
        """A plan step starts (``outcome`` ``None``) or ends (with its outcome)."""
        if outcome is None:
            self._send(EventKind.STEP_STARTED, "motion", step=step)
        else:
            self._send(EventKind.STEP_FINISHED, "motion", step=step, outcome=outcome)
