"""A task's step list: the primitives, their targets and the parameters each uses.

Each task states its steps in its own module (``hammr.tasks``); the geometry of every primitive
is documented in :mod:`hammr.plan`.
"""

from __future__ import annotations

from collections.abc import Mapping

from hammr.language import TaskSpec
from hammr.plan import Parameter, Step
from hammr.tasks import registry
from hammr.templates.reasons import justify_steps

__all__ = ["build_steps"]


def build_steps(spec: TaskSpec, parameters: Mapping[str, Parameter]) -> tuple[Step, ...]:
    """The task's steps for ``spec``, numbered and justified with ``parameters``."""
    return justify_steps(spec, registry.of_kind(spec.category).steps(spec), parameters)
