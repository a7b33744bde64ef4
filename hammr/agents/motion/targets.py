"""Which located object each step acts on: the stack cycle's block, the candidates for an
approach, the instance nearest the one shown for approval, and the re-look between stack cycles
(base frame, m).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.arm import Arm
from hammr.agents.motion.faults import _Fault
from hammr.agents.motion.state import _Run
from hammr.agents.perception import SceneEstimate
from hammr.agents.stacking import seat_height, stack_points
from hammr.errors import ApprovalError, BackendError, HammrError, InvalidInputError
from hammr.grounded import (
    GroundedPlan,
)
from hammr.perception.ground import Object3D
from hammr.plan import Plan, Primitive, Step

Relocate = Callable[[Plan, SceneEstimate], SceneEstimate]
"""Looks again before a stack cycle: ``(plan, scene so far) -> scene``."""


class Targets:
    """Which located object a step acts on.

    Args:
        robot: the robot (for the audit log).
        relocate: looks again before each stack cycle after the first, or ``None``.
    """

    def __init__(self, arm: Arm, relocate: Relocate | None) -> None:
        self._arm = arm
        self._relocate = relocate

    @staticmethod
    def seat(run: _Run, destination: Object3D) -> float:
        """z (m) of what a block put on ``destination`` comes to rest on: its top face, or in a
        stack the measured top of the blocks on it (:mod:`hammr.agents.stacking`)."""
        if not run.kind.stacks:
            return float(destination.top_z)
        return seat_height(destination, run.stacked, run.scene.stack_top)

    def around(self, run: _Run, phrase: str, index: int) -> NDArray[np.float64]:
        """The measured points around instance ``index`` of ``phrase`` (base frame, m); in a
        stack, with the points of the stack as it stands by then, which no image taken
        before it was built can show (:func:`hammr.agents.stacking.stack_points`)."""
        around = run.scene.points_around(phrase, index).astype(np.float64)
        if not run.kind.stacks or run.plan.destination is None:
            return around
        if phrase not in run.plan.objects:
            return around
        dest = run.scene.instances(run.plan.destination)[0]
        blocks = [*run.stacked, *run.scene.instances(phrase)[index : index + 1]]
        stack = stack_points(dest, blocks, self.seat(run, dest))
        return np.concatenate([around.reshape(-1, 3), stack]) if len(stack) else around

    def object(self, run: _Run, step: Step) -> Object3D:
        """The located object ``step`` acts on.

        Raises:
            InvalidInputError: the step has no target, or its instance was not located.
            ApprovalError: a sealed grounding shows the step acting on no object.
        """
        if step.target is None:
            raise InvalidInputError(f"Step {step.index} ({step.primitive.value}) has no target.")
        instances = run.scene.instances(step.target)
        if run.grounded is not None:
            return _nearest_shown(run.grounded, step, instances)
        index = self.instance_index(run, step)
        if index >= len(instances):
            raise InvalidInputError(
                f"Step {step.index} needs block {index + 1}, but only {len(instances)} "
                f"{step.target!r} were located."
            )
        return instances[index]

    @staticmethod
    def instance_index(run: _Run, step: Step) -> int:
        """Which instance of the step's target it means: the stack cycle's block, else 0."""
        if run.kind.stacks and step.target in run.plan.objects:
            return step.stack_level - run.first_level
        return 0

    def starts_later_cycle(self, run: _Run, step: Step) -> bool:
        """Whether ``step`` begins a stack cycle after the first (and the agent looks again)."""
        return (
            self._relocate is not None
            and run.kind.stacks
            and step.primitive is Primitive.APPROACH_ABOVE
            and step.stack_level > run.first_level
        )

    def look_again(self, run: _Run, step: Step) -> None:
        """Re-locate the remaining blocks; when perception fails keep the earlier estimate (and
        log); a fault of the backend (BackendError) halts."""
        assert self._relocate is not None
        copy = run.copy() if run.copy is not None else run.plan
        try:  # the look knows how many blocks the plan has stacked by now
            seen = self._relocate(copy, replace(run.scene, placed=step.stack_level))
        except BackendError as exc:  # a camera fault or a malformed frame: the backend's fault
            raise _Fault(f"The robot backend failed while looking again: {exc}") from exc
        except HammrError as exc:
            self._arm.log(
                "relocate_failed", digest=run.plan.digest, step=step.index, error=str(exc)
            )
            return
        if seen.stack_top is None:  # the stack went unseen: keep counting its blocks
            seen = replace(seen, stack_top=run.scene.stack_top)
        else:  # the measured top holds the blocks put there so far
            run.stacked = []
        run.scene = seen
        run.first_level = step.stack_level
        self._arm.log(
            "relocated", digest=run.plan.digest, step=step.index, objects=run.scene.summary()
        )

    def candidates(self, run: _Run, step: Step) -> list[tuple[int, Object3D]]:
        """The objects this approach may be about, in order: for a stack, the cycle's block
        first, then the other located blocks not yet picked; otherwise the one target."""
        obj = self.object(run, step)
        index = self.instance_index(run, step)
        if not run.kind.stacks or step.target not in run.plan.objects:
            return [(index, obj)]
        assert step.target is not None
        instances = run.scene.instances(step.target)
        # The cycle's block first: in a grounded run, the one nearest the block shown for
        # approval (a re-look may order the blocks differently), else the cycle's index.
        index = next((i for i, o in enumerate(instances) if o is obj), index)
        picked = run.picked or []
        order = [index, *(i for i in range(len(instances)) if i != index)]
        out = []
        for i in order:
            p = np.asarray(instances[i].position, dtype=float)
            if any(float(np.linalg.norm(p[:2] - q[:2])) < 0.02 for q in picked):
                continue
            out.append((i, instances[i]))
        shown = _shown_object(run, step)
        if shown is not None:  # the block the operator approved first (found again after a look)
            out.sort(key=lambda c: float(np.linalg.norm(np.asarray(c[1].position)[:2] - shown)))
        return out


def _shown_object(run: _Run, step: Step) -> NDArray[np.float64] | None:
    """``(2,)`` position of the object the sealed grounding shows for this step, if any."""
    if run.grounded is None:
        return None
    key = run.grounded.steps[step.index - 1].object
    for obj in run.grounded.objects:
        if obj.key == key:
            return np.asarray(obj.position, dtype=float)[:2]
    return None


def _index_of(instances: tuple[Object3D, ...], obj: Object3D) -> int | None:
    """Index of ``obj`` (by identity) among ``instances``, or ``None``."""
    for i, other in enumerate(instances):
        if other is obj:
            return i
    return None


def _nearest_shown(grounded: GroundedPlan, step: Step, instances: tuple[Object3D, ...]) -> Object3D:
    """The located instance nearest to the object the approved step acted on (a re-look may
    order the blocks differently); the tolerance check on the goal decides if it is near enough."""
    key = grounded.steps[step.index - 1].object
    if key is None:
        raise ApprovalError(f"Step {step.index} acts on no object in its sealed grounding.")
    shown = np.asarray(grounded.object(key).position, dtype=float)
    return min(instances, key=lambda o: float(np.linalg.norm(np.asarray(o.position) - shown)))
