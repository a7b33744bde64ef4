"""The reference system's published figures (the HAMMR paper, Table 1; its public code's times).

15 trials per task with GPT-5-mini, RLBench variation 0 of each task; each task's row is stated
in its own module (``PlanningTask.reference``). Kept only to be shown beside hammr's own figures
in tables and plots.
"""

from __future__ import annotations

from collections.abc import Mapping

from hammr.tasks import registry
from hammr.tasks.base import ReferenceFigures

__all__ = ["REFERENCE", "REFERENCE_EXECUTION_S", "REFERENCE_PLANNING_S", "ReferenceTask"]


ReferenceTask = ReferenceFigures
"""One row of the reference paper's Table 1 (each task module states its own)."""


def _reference() -> dict[str, ReferenceFigures]:
    return {t.name: t.reference for t in registry.all_tasks() if t.reference is not None}


REFERENCE: Mapping[str, ReferenceFigures] = registry.Derived(_reference)
"""Canonical task name -> the reference system's result, from the registered tasks."""

REFERENCE_EXECUTION_S = (16.0, 70.0)
"""Range of the reference code's measured execution time per trial, wall seconds."""

REFERENCE_PLANNING_S = (20.0, 49.0)
"""Range of its LLM planning time per trial, wall seconds."""
