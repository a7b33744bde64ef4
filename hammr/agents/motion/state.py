"""The mutable state of one execution (or one grounding) and small geometric helpers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hammr.agents.approach import ApproachChoice
from hammr.agents.motion.results import CancelToken
from hammr.agents.perception import SceneEstimate
from hammr.grounded import (
    GroundedPlan,
)
from hammr.perception.ground import Object3D
from hammr.plan import Plan


@dataclass
class _Run:
    """Mutable state of one execution."""

    plan: Plan
    scene: SceneEstimate
    target: Object3D | None = None  # the object the last approach / grasp was about
    held: Object3D | None = None  # the object held since the last successful grasp
    sim_time: float = 0.0
    yaw: float | None = None  # tool yaw chosen for the current object
    approach: tuple[float, float, float] | None = None  # tool approach kept (None: down)
    anchor: NDArray[np.float64] | None = None  # grasp point / touch point / reach centre
    choice: ApproachChoice | None = None  # the latest approach choice (reported once)
    picked: list[NDArray[np.float64]] | None = None  # where grasped blocks were picked up
    first_level: int = 0  # stack level of the scene estimate's first block (after a re-look)
    grounded: GroundedPlan | None = None  # the sealed grounding the motion is held to
    pressed_to: NDArray[np.float64] | None = None  # the latest press's commanded goal
    virtual: NDArray[np.float64] | None = None  # while grounding: where the tool would be
    virtual_yaw: float = 0.0  # while grounding: the yaw the tool would have
    cancel: CancelToken | None = None
    copy: Callable[[], Plan] | None = None  # fresh copies of the plan for callbacks
    stacked: list[Object3D] = field(default_factory=list)  # put on the stack since last seen


def _name(obj: Object3D | None) -> str:
    return "the object" if obj is None else repr(obj.phrase)


def _xy(obj: Object3D, z: float) -> NDArray[np.float64]:
    return np.array([obj.position[0], obj.position[1], z], dtype=float)
