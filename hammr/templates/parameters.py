"""A task's adjustable parameters at their defaults, metres.

Each task states its parameters (defaults, inclusive ranges, edit aliases) in its own module
(``hammr.tasks``); defaults and ranges start from the HAMMR reference system's parameter table
and add the numbers it left fixed (lift height, drop height, stack clearance).
"""

from __future__ import annotations

from hammr.plan import Category, Parameter
from hammr.tasks import registry
from hammr.tasks.base import ParameterSpec

__all__ = ["ParameterSpec", "default_parameters"]


def default_parameters(category: Category) -> dict[str, Parameter]:
    """The parameters of the task of kind ``category`` at their defaults, name -> Parameter."""
    return registry.of_kind(category).default_parameters()
