"""The tool yaw of a grasp, within the wrist's range, and whether the fingers fit around the
object (rad, base frame).
"""

from __future__ import annotations

import math

import numpy as np

from hammr.agents.grasp import (
    DEFAULT_MARGIN,
    best_grasp,
    candidate_yaws,
    check_grasp,
    footprint_extent,
    nearest_yaw_in_range,
    wrap_half_pi,
)
from hammr.agents.motion.arm import Arm
from hammr.agents.motion.state import _name, _Run
from hammr.agents.motion.targets import Targets
from hammr.errors import MotionError
from hammr.perception.ground import Object3D
from hammr.plan import Step

_SQUARE = 0.005
"""Footprints whose sides differ by less than this (m) are grasped across either side."""


class GraspYaw:
    """Tool yaw for grasps and the fingers' fit.

    Args:
        robot: the robot (its measured yaw, its wrist's range, its hand).
        targets: which object a step acts on and the points around it.
    """

    def __init__(self, arm: Arm, targets: Targets) -> None:
        self._arm = arm
        self._targets = targets
        self._hand = arm.hand

    def __call__(
        self,
        run: _Run,
        step: Step,
        obj: Object3D,
        grasp_offset: float | None,
        index: int | None = None,
    ) -> float | None:
        """Tool yaw (rad) for the grasp that follows this approach, within the wrist's range.

        From the points around the object: the yaw whose fingers land in free space with the
        most room (see :mod:`hammr.agents.grasp`). Where the points allow none, or the approach
        is not for a grasp: across the narrower side of the object's footprint. A yaw the
        wrist cannot take is turned by pi when that fits its range, else the best yaw within
        it is taken. A fixed wrist (``yaw_range`` ``None``) gets no yaw: the grasp is judged at
        the wrist's own yaw.

        Raises:
            MotionError: the fingers cannot fit around the object at any yaw the wrist can
                take (nothing has moved for this step).
        """
        current = run.virtual_yaw if run.virtual is not None else float(self._arm.state().tool_yaw)
        yaw_range = self._arm.capabilities.yaw_range
        grasping = grasp_offset is not None and step.target is not None
        if yaw_range is None:
            if grasping:
                assert grasp_offset is not None
                self._judge_fixed_wrist(run, step, obj, obj.top_z - grasp_offset, current)
            return None
        if grasping:
            assert grasp_offset is not None and step.target is not None
            if index is None:
                index = self._targets.instance_index(run, step)
            best = best_grasp(
                self._targets.around(run, step.target, index),
                obj.position,
                obj.top_z - grasp_offset,
                gripper=self._hand,
                preferred=current,
                yaw_range=yaw_range,
            )
            if best is not None:
                if best.obstructions and not self._fits_somewhere(obj, yaw_range):
                    raise MotionError(self._too_wide(obj))
                return best.yaw
        if obj.yaw is None:
            return None
        sx, sy = float(obj.size[0]), float(obj.size[1])
        if abs(sx - sy) > _SQUARE:
            wanted = [obj.yaw if sx < sy else obj.yaw + math.pi / 2]
        else:
            wanted = [obj.yaw, obj.yaw + math.pi / 2]
        fitted = [nearest_yaw_in_range(y, yaw_range) for y in wanted]
        yaw = min(
            fitted,
            key=lambda y: (footprint_extent(obj.size, obj.yaw, y), abs(wrap_half_pi(y - current))),
        )
        if grasping and not self._fits(obj, yaw):
            raise MotionError(self._too_wide(obj))
        return yaw

    def _fits(self, obj: Object3D, yaw: float) -> bool:
        """Whether the object's footprint fits between the open fingers at ``yaw``."""
        extent = footprint_extent(obj.size, obj.yaw, yaw)
        return extent <= self._hand.max_opening - 2 * DEFAULT_MARGIN

    def _fits_somewhere(self, obj: Object3D, yaw_range: tuple[float, float]) -> bool:
        return any(self._fits(obj, yaw) for yaw in candidate_yaws(yaw_range))

    def _too_wide(self, obj: Object3D) -> str:
        return (
            f"The fingers cannot fit around {_name(obj)}: it is about "
            f"{float(min(obj.size[0], obj.size[1])) * 100:.1f} cm across at its narrowest and "
            f"the gripper opens {self._hand.max_opening * 100:.1f} cm at most."
        )

    def _judge_fixed_wrist(
        self, run: _Run, step: Step, obj: Object3D, grasp_z: float, yaw: float
    ) -> None:
        """A wrist without yaw control grasps at its own yaw: refuse (before moving) when the
        fingers cannot fit there."""
        assert step.target is not None
        targets = self._targets
        points = targets.around(run, step.target, targets.instance_index(run, step))
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts) >= 10:
            check = check_grasp(pts, obj.position, grasp_z, yaw, self._hand)
            if check.obstructions == 0:
                return
            if self._fits(obj, yaw):
                reason = "a finger or the hand would come down on something beside it"
            else:
                reason = "the object is wider than the open fingers along their closing axis"
        elif self._fits(obj, yaw):
            return
        else:
            reason = "the object is wider than the open fingers along their closing axis"
        raise MotionError(
            f"The wrist cannot turn (fixed at yaw {math.degrees(yaw):.0f} deg) and the fingers "
            f"cannot fit around {_name(obj)} there: {reason}."
        )
