"""The reference system's published figures (the HAMMR paper, Table 1; its public code's times).

15 trials per task with GPT-5-mini, RLBench variation 0 of each task. Kept here only to be shown
beside hammr's own figures in tables and plots.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["REFERENCE", "REFERENCE_EXECUTION_S", "REFERENCE_PLANNING_S", "ReferenceTask"]


@dataclass(frozen=True)
class ReferenceTask:
    """One row of the reference paper's Table 1."""

    successes: int
    trials: int
    cause: str | None

    @property
    def rate(self) -> float:
        """Success rate in [0, 1]."""
        return self.successes / self.trials


REFERENCE: dict[str, ReferenceTask] = {
    "reach_target": ReferenceTask(15, 15, None),
    "push_button": ReferenceTask(15, 15, None),
    "pick_and_lift": ReferenceTask(12, 15, "grasp misalignment"),
    "put_rubbish_in_bin": ReferenceTask(12, 15, "perception noise"),
    "stack_blocks": ReferenceTask(13, 15, "placement instability"),
}
"""Canonical task name -> the reference system's result."""

REFERENCE_EXECUTION_S = (16.0, 70.0)
"""Range of the reference code's measured execution time per trial, wall seconds."""

REFERENCE_PLANNING_S = (20.0, 49.0)
"""Range of its LLM planning time per trial, wall seconds."""
