"""The templates: a task's plan from its module's facts (``hammr.tasks``), built one way.

Rooms: :mod:`~hammr.templates.parameters` (defaults and ranges), :mod:`~hammr.templates.steps`
(the step list), :mod:`~hammr.templates.reasons` (justifications), :mod:`~hammr.templates.risk`
(risk from structure), :mod:`~hammr.templates.sequence` (:func:`check_sequence`, the
dependency rule every edited plan must still satisfy) and :mod:`~hammr.templates.build`
(:func:`build_plan`, the plan of a task spec). Every name is re-exported here.
"""

from __future__ import annotations

from hammr.templates.build import build_plan
from hammr.templates.parameters import ParameterSpec, default_parameters
from hammr.templates.reasons import justify_steps
from hammr.templates.risk import assess_risk
from hammr.templates.sequence import check_sequence
from hammr.templates.steps import build_steps

__all__ = [
    "ParameterSpec",
    "assess_risk",
    "build_plan",
    "build_steps",
    "check_sequence",
    "default_parameters",
    "justify_steps",
]
