"""The mutable state of one execution (or one grounding), what it has done so far, and small
geometric helpers (base frame, m)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hammr.agents.approach import ApproachChoice
from hammr.agents.motion.kinds import TaskKind, kind_of
from hammr.agents.motion.results import CancelToken
from hammr.agents.perception import SceneEstimate
from hammr.grounded import (
    GroundedPlan,
)
from hammr.perception.ground import Object3D
from hammr.plan import Plan, Primitive, Step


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

    @property
    def kind(self) -> TaskKind:
        """How the plan's kind of task shapes its motion (:mod:`.kinds`)."""
        return kind_of(self.plan)

    def previous(self, step: Step) -> Primitive | None:
        """The primitive of the step before ``step``, or ``None``."""
        previous = [s for s in self.plan.steps if s.index < step.index]
        return previous[-1].primitive if previous else None

    def after_descent(self, step: Step) -> bool:
        """Whether ``step`` follows a grasp descent (a close there is a grasp)."""
        return self.previous(step) is Primitive.DESCEND_TO_GRASP

    def stacks_down(self, step: Step) -> bool:
        """Whether opening the gripper at ``step`` lets a block go onto a stack."""
        return self.kind.stacks and self.previous(step) is Primitive.PLACE

    def last_motion(self, step: Step) -> Primitive | None:
        """The primitive of the last step before ``step`` that moved the tool."""
        moving = [
            s.primitive
            for s in self.plan.steps
            if s.index < step.index
            and s.primitive not in (Primitive.OPEN_GRIPPER, Primitive.CLOSE_GRIPPER)
        ]
        return moving[-1] if moving else None

    def approach_vector(self) -> NDArray[np.float64]:
        """The unit vector the tool comes in along (base frame): the kept approach, else
        straight down."""
        return np.array(self.approach if self.approach is not None else (0.0, 0.0, -1.0))


def _name(obj: Object3D | None) -> str:
    return "the object" if obj is None else repr(obj.phrase)


def _xy(obj: Object3D, z: float) -> NDArray[np.float64]:
    return np.array([obj.position[0], obj.position[1], z], dtype=float)
