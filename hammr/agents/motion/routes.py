"""Free moves that keep clear of the other objects (:mod:`hammr.agents.clearance`)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from hammr.agents.approach import assisted_elsewhere, reach_memo
from hammr.agents.clearance import CLEARANCE, box_points, clear_route
from hammr.agents.motion.arm import Arm
from hammr.agents.motion.results import _fmt, _round
from hammr.agents.motion.state import _Run
from hammr.errors import MotionError
from hammr.perception.ground import Object3D
from hammr.plan import Primitive, Step

_REGIONS = frozenset({"zone"})
"""Object kinds that mark a region of space (a lift target), not a body to keep clear of."""


class Routes:
    """Waypoints that keep ``CLEARANCE`` from what is around.

    Args:
        robot: the robot (asked where it reaches; its hand; its audit log).
    """

    def __init__(self, arm: Arm) -> None:
        self._arm = arm

    def __call__(
        self, run: _Run, step: Step, start: NDArray[np.float64], goal: NDArray[np.float64]
    ) -> list[NDArray[np.float64]]:
        """Waypoints from ``start`` to ``goal`` keeping ``CLEARANCE`` from the other objects.

        Raises:
            MotionError: the detour that clears them is out of the robot's reach (before
                anything moves in this step).
        """
        points, hang, radius = self._obstacles(run, step)
        route, level = clear_route(start, goal, points, hang=hang, radius=radius)
        if level is None:
            return route
        robot = reach_memo(run.scene, self._arm.backend)
        for i, point in enumerate(route[:-1]):
            answer = robot.reachable(point, yaw=run.yaw, approach=run.approach)
            if answer.reachable and answer.assist is not None and i > 0:
                answer = assisted_elsewhere(answer, "the waypoint before")
            if not answer.reachable:
                raise MotionError(
                    f"Step {step.index}: no clear path to {_fmt(goal)}: keeping "
                    f"{CLEARANCE * 100:.0f} cm from the objects around needs the tool at "
                    f"{level:.3f} m, out of reach ({answer.reason}). Nothing moved in this step."
                )
        if run.virtual is None:
            self._arm.log(
                "path_cleared",
                digest=run.plan.digest,
                step=step.index,
                height=round(level, 4),
                clearance=CLEARANCE,
                hang=round(hang, 4),
                waypoints=[_round(p) for p in route],
            )
        return route

    def _obstacles(self, run: _Run, step: Step) -> tuple[NDArray[np.float64], float, float]:
        """What a free move must keep clear of: ``(points (N, 3), hang, radius)`` (m).

        Points: the measured surroundings of the step's object and the footprints of every
        other located object, sampled up to its top; the object acted on (the one approached,
        the one held, the destination) is left out. ``hang``: how far the moving body reaches
        below the tool centre point (the fingertips, or the held object's underside);
        ``radius``: its horizontal reach (the hand, or the held object).
        """
        gripper = self._arm.backend.gripper
        hand = float(math.hypot(gripper.hand_half_length, gripper.hand_half_width))
        hang, radius = float(gripper.tip_offset), hand
        held = run.held if step.primitive is Primitive.TRANSPORT_TO else None
        if held is not None and run.anchor is not None:
            underside = float(held.position[2]) - float(held.size[2]) / 2.0
            hang = max(hang, float(run.anchor[2]) - underside)
            radius = max(radius, float(np.hypot(held.size[0], held.size[1])) / 2.0)
        acted = [o for o in (run.target, held) if o is not None]
        parts: list[NDArray[np.float64]] = []
        if step.target is not None:
            for i, obj in enumerate(run.scene.instances(step.target)):
                if step.primitive is Primitive.TRANSPORT_TO or obj is run.target:
                    acted.append(obj)
                    if obj.kind not in _REGIONS:  # a region's own points surround its goal
                        around = run.scene.points_around(step.target, i).astype(np.float64)
                        if obj is run.target and step.primitive is Primitive.APPROACH_ABOVE:
                            around = _outside_footprint(around, obj)  # its own surface
                        parts.append(around)
        for instances in run.scene.objects.values():
            for obj in instances:
                if any(obj is a for a in acted) or obj.kind in _REGIONS:
                    continue
                parts.append(box_points(obj.position, obj.size, obj.yaw, obj.top_z))
        points = np.concatenate(parts) if parts else np.empty((0, 3))
        return points, hang, radius


def _outside_footprint(points: NDArray[np.float64], obj: Object3D) -> NDArray[np.float64]:
    """The ``(N, 3)`` points outside ``obj``'s measured footprint grown by 1 cm (base frame)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    yaw = 0.0 if obj.yaw is None else float(obj.yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    d = pts[:, :2] - np.asarray(obj.position, dtype=float)[:2]
    u, v = d @ np.array([c, s]), d @ np.array([-s, c])
    half = np.asarray(obj.size, dtype=float)[:2] / 2.0 + 0.01
    inside = (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])
    return np.asarray(pts[~inside])
