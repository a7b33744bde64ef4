"""Why each step is there: its task's justification, naming its parameters and their values."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Literal

from hammr.language import TaskSpec
from hammr.plan import Parameter, Primitive, Step
from hammr.tasks import registry

__all__ = ["justify_steps"]

P = Primitive


def justify_steps(
    spec: TaskSpec, steps: Sequence[Step], parameters: Mapping[str, Parameter]
) -> tuple[Step, ...]:
    """Renumber ``steps`` from 1 and write each one's justification and gripper state."""
    task = registry.of_kind(spec.category)
    out: list[Step] = []
    gripper: Literal["open", "closed"] | None = None
    holding = False
    for i, step in enumerate(steps, start=1):
        text = task.reason(spec, step, parameters, holding)
        if step.primitive is P.OPEN_GRIPPER:
            gripper, holding = "open", False
        elif step.primitive is P.CLOSE_GRIPPER:
            holding = bool(out) and out[-1].primitive is P.DESCEND_TO_GRASP
            gripper = "closed"
        out.append(
            Step(
                index=i,
                primitive=step.primitive,
                target=step.target,
                parameters=step.parameters,
                justification=text,
                gripper_after=gripper,
                stack_level=step.stack_level,
            )
        )
    return tuple(out)
