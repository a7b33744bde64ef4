"""Pushing an object along the table: APPROACH_BEHIND and PUSH_TO (geometry in :mod:`hammr.plan`).

The push runs on the line from the object's centre through the destination's centre (both
located by perception), with the tool pointing straight down. Where the wrist turns, the tool
is yawed so that the closed fingers meet the object side by side (the closing axis across the
push): a flat face as wide as both fingers, against which a block turns face-on and then slides
straight. A wrist that cannot turn keeps its yaw (``yaw=None``) and pushes with whatever face
its fingers show: the push direction need not follow the wrist, and the fingers' footprint is
measured along the push whatever the yaw.

Positions are in the robot base frame (m), speeds in m/s.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.arm import Arm
from hammr.agents.motion.moves import Blocked, Moves
from hammr.agents.motion.primitives import Goal
from hammr.agents.motion.results import StepOutcome
from hammr.agents.motion.routes import Routes
from hammr.agents.motion.state import _Run
from hammr.agents.motion.targets import Targets
from hammr.errors import MotionError
from hammr.perception.ground import Object3D
from hammr.plan import Step

__all__ = ["ApproachBehind", "PushLine", "PushTo", "push_line", "push_yaw"]


SEGMENT = 0.025
"""Longest single move of a push, m."""
BACK_OFF = 0.015
"""How far the tool draws back along the line after the push (m), so that it rises without
touching the object."""
PROGRESS = 0.001
"""Least gain along the line (m) of a try that contact held back, for the push to go on."""
TRIES = 10
"""Most tries of one move of a push that contact holds back."""


class PushLine:
    """The line of one push (base frame, m).

    Attributes:
        start: ``(2,)`` tool-centre xy where the tool comes down, behind the object.
        end: ``(2,)`` tool-centre xy where the push stops.
        direction: ``(2,)`` unit vector of the push.
        table: z of the surface the object slides on (the destination's top face), m.
    """

    def __init__(
        self,
        start: NDArray[np.float64],
        end: NDArray[np.float64],
        direction: NDArray[np.float64],
        table: float,
    ) -> None:
        self.start, self.end, self.direction, self.table = start, end, direction, table


def _half_extent(size_x: float, size_y: float, yaw: float, direction: NDArray[np.float64]) -> float:
    """Half the extent (m) along ``direction`` of a ``size_x`` by ``size_y`` rectangle turned
    by ``yaw`` rad about +z."""
    c, s = math.cos(yaw), math.sin(yaw)
    along_x = abs(float(direction[0] * c + direction[1] * s))
    along_y = abs(float(-direction[0] * s + direction[1] * c))
    return 0.5 * (size_x * along_x + size_y * along_y)


def push_line(
    arm: Arm, obj: Object3D, dest: Object3D, values: dict[str, float], yaw: float
) -> PushLine:
    """Where the push of ``obj`` onto ``dest`` starts and stops, for a tool at ``yaw`` rad.

    Raises:
        MotionError: the object already sits on the destination's centre (no direction to
            push in; nothing moves).
    """
    here = np.asarray(obj.position, dtype=float)[:2]
    there = np.asarray(dest.position, dtype=float)[:2]
    offset = there - here
    distance = float(np.linalg.norm(offset))
    if distance < 1e-3:
        raise MotionError(
            f"The {obj.phrase} already sits on the {dest.phrase}'s centre: there is no line to "
            "push it along. Nothing moved."
        )
    u = offset / distance
    obj_yaw = 0.0 if obj.yaw is None else float(obj.yaw)
    size_x, size_y = float(obj.size[0]), float(obj.size[1])
    hand = arm.hand  # the closed fingers: two pads pressed together, turned by the tool's yaw
    fingers = _half_extent(2.0 * hand.finger_depth, hand.finger_width, yaw, u)
    # it starts as it stands (a corner may face the tool) and ends face-on to the fingers
    start = (
        here - (_half_extent(size_x, size_y, obj_yaw, u) + fingers + values["push_standoff"]) * u
    )
    end = there + (values["push_overshoot"] - 0.5 * min(size_x, size_y) - fingers) * u
    return PushLine(start, end, u, float(dest.top_z))


def push_yaw(arm: Arm, direction: NDArray[np.float64]) -> float | None:
    """The tool yaw (rad) that puts the closing axis across the push ``direction`` (the
    fingers side by side against the object), within the wrist's range; ``None`` for a wrist
    that cannot turn (it keeps its yaw)."""
    span = arm.capabilities.yaw_range
    if span is None:
        return None
    across = math.atan2(float(direction[1]), float(direction[0])) + math.pi / 2.0
    for turn in (0.0, -math.pi, math.pi, -2.0 * math.pi, 2.0 * math.pi):
        yaw = across + turn
        if span[0] <= yaw <= span[1]:
            return yaw
    return None


def _tool_yaw(run: _Run, arm: Arm) -> float:
    """The tool's yaw for the push (rad): the one chosen for it, else the grounding's virtual
    one, else the measured one."""
    if run.yaw is not None:
        return float(run.yaw)
    if run.virtual is not None:
        return float(run.virtual_yaw)
    return float(arm.state().tool_yaw)


def _block(run: _Run, targets: Targets, step: Step) -> Object3D:
    """The object the plan pushes (its first object), as perception located it."""
    phrase = run.plan.objects[0]
    probe = step.model_copy(update={"target": phrase})
    return targets.object(run, probe)


def _destination(run: _Run, targets: Targets, step: Step) -> Object3D:
    """The destination the plan pushes onto."""
    if run.plan.destination is None:
        raise MotionError(f"Step {step.index}: a push needs a destination; the plan has none.")
    probe = step.model_copy(update={"target": run.plan.destination})
    return targets.object(run, probe)


class ApproachBehind:
    """APPROACH_BEHIND(obj): above the push's start, ``approach_height`` over the object's
    top, on a route kept clear of the other objects, the tool pointing straight down and yawed
    for the push (:func:`push_yaw`)."""

    def __init__(self, arm: Arm, targets: Targets, routes: Routes, moves: Moves) -> None:
        self._arm, self._targets, self._routes, self._moves = arm, targets, routes, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """Above the start of the push line."""
        obj = self._targets.object(run, step)
        dest = _destination(run, self._targets, step)
        offset = np.asarray(dest.position, dtype=float)[:2] - np.asarray(obj.position)[:2]
        run.approach, run.choice, run.anchor = None, None, None
        run.yaw = push_yaw(self._arm, offset)
        line = push_line(self._arm, obj, dest, values, _tool_yaw(run, self._arm))
        z = float(obj.top_z) + values["approach_height"]
        return np.array([line.start[0], line.start[1], z]), None

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Along the clear route to ``goal``.

        Raises:
            ApprovalError: no live seal permits ``step`` (nothing moves).
        """
        self._arm.drive.permit(run, step)
        waypoints = self._routes(run, step, self._arm.here(run), goal)
        return self._moves(run, step, waypoints, speed)


class PushTo:
    """PUSH_TO(dest): straight down to ``push_height`` behind the object, then along the line
    at ``push_speed`` to where the object's centre is ``push_overshoot`` past the
    destination's centre, then :data:`BACK_OFF` back along the line."""

    def __init__(self, arm: Arm, targets: Targets, moves: Moves) -> None:
        self._arm, self._targets, self._moves = arm, targets, moves

    def goal(
        self, run: _Run, step: Step, here: NDArray[np.float64], values: dict[str, float]
    ) -> Goal:
        """Where the tool rests after the push: :data:`BACK_OFF` back from its end, at the
        push height."""
        line = self._line(run, step, values)
        z = line.table + values["push_height"] + self._arm.tip
        rest = line.end - BACK_OFF * line.direction
        return np.array([rest[0], rest[1], z]), values["push_speed"]

    def carry_out(
        self, run: _Run, step: Step, goal: NDArray[np.float64], speed: float | None
    ) -> StepOutcome:
        """Down behind the object (slowly), then along the line to ``goal`` at ``speed`` in
        moves of at most :data:`SEGMENT`. A move that contact held back (the object stuck for
        a moment, turning against the fingers) is sent again from where it stopped, while
        each try gains at least :data:`PROGRESS` along the line (at most :data:`TRIES`
        tries); the step fails at a try that gains less, after the last try, or at any other
        failed move.

        Raises:
            ApprovalError: no live seal permits ``step`` (nothing moves, nothing is reckoned).
        """
        self._arm.drive.permit(run, step)
        values = {name: p.value for name, p in run.plan.parameters.items()}
        line = self._line(run, step, values)
        down = np.array([line.start[0], line.start[1], float(goal[2])])
        outcome = self._moves(run, step, [down], self._arm.slow)
        if not outcome.success:
            return outcome
        spent = outcome.sim_time
        end = np.array([line.end[0], line.end[1], float(goal[2])])
        pieces = max(1, math.ceil(float(np.linalg.norm(end[:2] - down[:2])) / SEGMENT))
        waypoints = [down + (end - down) * (i / pieces) for i in range(1, pieces + 1)]
        for waypoint in [*waypoints, goal]:
            for _ in range(TRIES):
                before = self._arm.here(run)
                held: list[bool] = []
                outcome = self._moves(run, step, [waypoint], speed, blocked=_noting(held))
                spent += outcome.sim_time
                if outcome.success or not held or outcome.reached is None:
                    break
                gained = float((outcome.reached - before)[:2] @ line.direction)
                if gained < PROGRESS:
                    detail = (
                        f"{outcome.detail}; the push gained {gained * 1000:.1f} mm in its last "
                        "try: the object is stuck."
                    )
                    return replace(outcome, detail=detail, sim_time=spent)
            if not outcome.success:
                return replace(outcome, sim_time=spent)
        return replace(outcome, sim_time=spent)

    def _line(self, run: _Run, step: Step, values: dict[str, float]) -> PushLine:
        obj = _block(run, self._targets, step)
        dest = self._targets.object(run, step)
        return push_line(self._arm, obj, dest, values, _tool_yaw(run, self._arm))


def _noting(held: list[bool]) -> Blocked:
    """A judge of a move that contact stopped short: it notes the stop in ``held`` and fails
    the move (the push decides whether to try again)."""

    def judge(*_: object) -> None:
        held.append(True)

    return judge
