"""Grounding a plan: the objects, tool goals, yaws and speeds it will use (moves nothing). Whether
the world still matches a sealed grounding is the Motion agent's own look
(:mod:`hammr.agents.motion.look`).
"""

from __future__ import annotations

import numpy as np

from hammr.agents.motion.arm import Arm
from hammr.agents.motion.state import _Run
from hammr.agents.motion.step import Steps
from hammr.agents.motion.targets import Targets, _index_of
from hammr.agents.perception import SceneEstimate
from hammr.errors import InvalidInputError
from hammr.grounded import (
    DEFAULT_TOLERANCE,
    DetectionImage,
    GroundedObject,
    GroundedPlan,
    GroundedStep,
)
from hammr.perception.ground import Object3D
from hammr.plan import Plan, Primitive


class Grounding:
    """Binds a plan to a scene (:meth:`hammr.agents.MotionAgent.ground`), reckoning each
    step's goal as its primitive would (:class:`~hammr.agents.motion.step.Steps`).

    Args:
        robot: the robot (its measured pose, its speeds).
        targets: which object each step means.
        steps: the primitives' goals.
    """

    def __init__(self, arm: Arm, targets: Targets, steps: Steps) -> None:
        self._arm = arm
        self._targets = targets
        self._steps = steps

    def __call__(
        self,
        plan: Plan,
        scene: SceneEstimate,
        *,
        image: DetectionImage | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
    ) -> GroundedPlan:
        """Bind ``plan`` to ``scene`` (see :meth:`hammr.agents.MotionAgent.ground`)."""
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)):
            raise InvalidInputError("tolerance must be a distance in metres.")
        if not 0.0 < tolerance <= 0.1:
            raise InvalidInputError("tolerance must be in (0, 0.1] m.")
        state = self._arm.state()
        targets = self._targets
        run = _Run(
            plan=plan,
            scene=scene,
            virtual=np.array(state.tool_position, dtype=float),
            virtual_yaw=float(state.tool_yaw),
        )
        start = tuple(float(v) for v in run.virtual)  # type: ignore[union-attr]
        objects: dict[str, GroundedObject] = {}
        steps: list[GroundedStep] = []
        held_key: str | None = None  # the grounded object the hand would hold
        below: list[str] = []  # the grounded blocks the plan would have put on the stack
        for step in plan.steps:
            p = step.primitive
            if p is Primitive.OPEN_GRIPPER or p is Primitive.CLOSE_GRIPPER:
                closing = p is Primitive.CLOSE_GRIPPER
                if closing and run.target is not None and run.after_descent(step):
                    run.held = run.target
                if not closing:
                    if run.held is not None and run.stacks_down(step):
                        run.stacked.append(run.held)
                        if held_key is not None:
                            below.append(held_key)
                    run.held = None
                steps.append(
                    GroundedStep(
                        index=step.index,
                        primitive=p,
                        gripper="close" if closing else "open",
                    )
                )
                continue
            goal, speed = self._steps.goal(run, step)
            key = None
            if step.target is not None:
                obj = targets.object(run, step)
                index = targets.instance_index(run, step)
                if run.target is not None and run.target.phrase == obj.phrase:
                    chosen = _index_of(run.scene.instances(obj.phrase), run.target)
                    if chosen is not None:
                        obj, index = run.target, chosen
                key = f"{obj.phrase}#{index + 1}"
                objects.setdefault(key, _grounded_object(key, obj, index))
                if p is Primitive.DESCEND_TO_GRASP:
                    held_key = key
            seat = None
            if run.kind.stacks and p in (Primitive.TRANSPORT_TO, Primitive.PLACE):
                assert step.target is not None
                seat = targets.seat(run, targets.object(run, step))
            run.virtual = goal
            if run.yaw is not None:
                run.virtual_yaw = run.yaw
            steps.append(
                GroundedStep(
                    index=step.index,
                    primitive=p,
                    object=key,
                    tool_goal=(float(goal[0]), float(goal[1]), float(goal[2])),
                    relative=p in (Primitive.LIFT, Primitive.RETRACT),
                    yaw=run.yaw,
                    speed=self._arm.resolved(speed),
                    approach=run.approach,
                    approach_reason=(
                        run.choice.reason
                        if p is Primitive.APPROACH_ABOVE and run.choice is not None
                        else None
                    ),
                    stack_top=seat,
                    stack_below=tuple(below) if seat is not None else (),
                )
            )
        return GroundedPlan(
            plan_digest=plan.digest,
            task=plan.task,
            objects=tuple(objects.values()),
            steps=tuple(steps),
            tolerance=float(tolerance),
            start_tool_position=start,  # type: ignore[arg-type]
            image=image,
        )


def _grounded_object(key: str, obj: Object3D, index: int) -> GroundedObject:
    return GroundedObject(
        key=key,
        phrase=obj.phrase,
        instance=index,
        position=(float(obj.position[0]), float(obj.position[1]), float(obj.position[2])),
        top_z=float(obj.top_z),
        size=(float(obj.size[0]), float(obj.size[1]), float(obj.size[2])),
        yaw=None if obj.yaw is None else float(obj.yaw),
        confidence=min(max(float(obj.confidence), 0.0), 1.0),
        cameras=tuple(obj.cameras),
        source=obj.source,
    )
