"""The plan the templates build for a task spec: its default parameters, its steps (checked
against the sequence rule) and its risk. The planner makes plans with it and the approval gate
derives them again with it, so the two can never build differently."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hammr.language import TaskSpec
from hammr.plan import Plan
from hammr.tasks import registry
from hammr.templates.parameters import default_parameters
from hammr.templates.risk import assess_risk
from hammr.templates.sequence import check_sequence
from hammr.templates.steps import build_steps

__all__ = ["build_plan"]


def build_plan(command: str, spec: TaskSpec, *, metadata: Mapping[str, Any] | None = None) -> Plan:
    """The version-1 plan of ``spec`` for ``command`` (``metadata``: how it was made, outside
    the digest).

    Raises:
        EditError: the steps break the sequence rule; ValidationError: a field of the plan is
            invalid.
    """
    task = registry.of_kind(spec.category)
    parameters = default_parameters(spec.category)
    steps = build_steps(spec, parameters)
    check_sequence(spec, steps)
    risk, reason = assess_risk(spec)
    return Plan(
        command=command,
        category=spec.category,
        color=spec.color,
        count=spec.count,
        objects=spec.objects,
        destination=spec.destination,
        task=task.name,
        steps=steps,
        risk=risk,
        risk_reason=reason,
        parameters=parameters,
        metadata=dict(metadata or {}),
    )
