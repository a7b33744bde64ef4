"""Risk from the task's structure alone, never from the command's words."""

from __future__ import annotations

from hammr.language import TaskSpec
from hammr.plan import RiskLevel
from hammr.tasks import registry

__all__ = ["assess_risk"]


def assess_risk(spec: TaskSpec) -> tuple[RiskLevel, str]:
    """Risk from the task's structure alone (never from the command's words): its task's rule."""
    return registry.of_kind(spec.category).risk(spec)
