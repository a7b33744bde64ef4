"""How the tool comes at an object: straight down, tilted or closer, chosen by asking the robot
(:mod:`hammr.agents.approach`); the pre-point and the anchor (base frame, m).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from hammr.agents.approach import (
    ApproachChoice,
    PointsFor,
    ReachQuery,
    assisted_elsewhere,
    choose_approach,
    hand_obstructions,
    reach_memo,
    tool_frame,
)
from hammr.agents.motion.arm import Arm
from hammr.agents.motion.results import _round
from hammr.agents.motion.state import _Run, _xy
from hammr.agents.motion.targets import Targets
from hammr.agents.motion.yaw import _SQUARE, GraspYaw
from hammr.agents.stacking import seat_height
from hammr.backend import Capabilities, Reachability
from hammr.errors import MotionError
from hammr.perception.ground import Object3D
from hammr.plan import Primitive, Step

_YAW_SLACK = math.radians(12.0)
"""How far off an elongated object's narrow axis a grasp may turn when the arm needs it, rad."""


def summarize_refusals(refusals: list[str]) -> str:
    """The robot's refusals of the candidate ways in, one of each kind: refusals that differ
    only in their numbers (``"tilt 8 deg towards the base: the hand would meet 7 measured
    points ..."``) are given once, the first, with how many more there were."""
    groups: dict[str, list[str]] = {}
    for refusal in dict.fromkeys(refusals):
        _, _, why = refusal.partition(": ")
        groups.setdefault(re.sub(r"\d+(\.\d+)?", "#", why), []).append(refusal)
    return "; ".join(
        items[0] + (f" (and {len(items) - 1} more like it)" if len(items) > 1 else "")
        for items in groups.values()
    )


def back_along(approach: NDArray[np.float64] | None, height: float) -> NDArray[np.float64]:
    """The displacement (base frame, m) that raises the tool by ``height`` m back along
    ``approach`` (a unit vector from the wrist towards the fingertips): ``-approach`` scaled so
    that its vertical part is ``height``. Straight up when ``approach`` is ``None`` or
    vertical."""
    if approach is None:
        return np.array([0.0, 0.0, height])
    a = np.asarray(approach, dtype=float)
    return -a * (height / abs(float(a[2])))


class Approaches:
    """The choice of approach for each APPROACH_ABOVE step.

    Args:
        robot: the robot, asked where it reaches (and its hand, its audit log).
        targets: which objects a step may be about, the points around them, a stack's seat.
        grasp_yaw: the tool yaw of a grasp.
    """

    def __init__(self, arm: Arm, targets: Targets, grasp_yaw: GraspYaw) -> None:
        self._arm = arm
        self._targets = targets
        self._grasp_yaw = grasp_yaw

    def __call__(self, run: _Run, step: Step, values: dict[str, float]) -> NDArray[np.float64]:
        """Choose how the tool comes at the step's object; the pre-point (base frame, m).

        Raises:
            MotionError: no way in reaches every point the following steps need (before
                anything moves); the message carries the robot's reasons.
        """
        candidates = self._targets.candidates(run, step)
        refusals: list[str] = []
        tilted: tuple[Object3D, tuple[ApproachChoice, NDArray[np.float64]]] | None = None
        for index, obj in candidates:
            found = self._approach_for(run, step, values, index, obj)
            if isinstance(found, list):
                refusals.extend(found)
                continue
            if found[0].approach is not None and run.grounded is None and len(candidates) > 1:
                # Blocks of a stack are interchangeable: one the arm reaches straight down is
                # taken before one it must tilt to (a block held tilted may turn in the grip).
                tilted = tilted or (obj, found)
                continue
            return self._take(run, step, obj, *found)
        if tilted is not None:
            return self._take(run, step, tilted[0], *tilted[1])
        why = summarize_refusals(refusals) or "no candidate"
        raise MotionError(
            f"Step {step.index}: no way in to the {step.target!r} that the arm reaches "
            f"(straight down or tilted): {why}. Nothing moved in this step."
        )

    def _take(
        self,
        run: _Run,
        step: Step,
        obj: Object3D,
        choice: ApproachChoice,
        anchor: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Make ``choice`` onto ``obj`` the run's way in; the pre-point (base frame, m)."""
        run.target, run.anchor, run.choice = obj, anchor, choice
        run.yaw, run.approach = choice.yaw, choice.approach
        if run.kind.stacks:
            run.picked = [*(run.picked or []), np.array(obj.position, dtype=float)]
        if run.virtual is None:  # grounding shows it in the grounded plan; execution logs it
            self._arm.log(
                "approach_chosen",
                digest=run.plan.digest,
                step=step.index,
                target=obj.phrase,
                position=_round(obj.position),
                **choice.to_dict(),
            )
        return anchor - choice.offset * choice.vector

    def _approach_for(
        self, run: _Run, step: Step, values: dict[str, float], index: int, obj: Object3D
    ) -> tuple[ApproachChoice, NDArray[np.float64]] | list[str]:
        """The chosen way in to ``obj`` and its anchor point, or the robot's refusals."""
        height = values["approach_height"]
        kind = run.kind
        obstructed: Callable[[NDArray[np.float64], float | None], int] | None = None
        if "grasp_offset" in values and not kind.presses:
            anchor = _xy(obj, obj.top_z - values["grasp_offset"])
            back = float(obj.position[2]) + height - float(anchor[2])
            yaw = self._grasp_yaw(run, step, obj, values["grasp_offset"], index)
            yaws: list[float | None] = [yaw]
            if yaw is not None and obj.yaw is not None:
                sx, sy = float(obj.size[0]), float(obj.size[1])
                if abs(sx - sy) <= _SQUARE:
                    yaws.append(yaw + math.pi / 2)
                else:  # an elongated object still fits a little off its narrow axis
                    yaws += [yaw + _YAW_SLACK, yaw - _YAW_SLACK]

            carry = self._carry_goal(run, step, values)

            def points(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
                return [anchor - off * a, anchor, *_after_grasp(anchor, a, values, carry)]

            around = self._targets.around(run, obj.phrase, index)
            gripper = self._arm.backend.gripper

            def hits(a: NDArray[np.float64], yaw: float | None) -> int:
                if yaw is None:
                    return 0
                return hand_obstructions(around, anchor, tool_frame(yaw, a), gripper)

            obstructed = hits

            what = f"the grasp of the {obj.phrase!r}"
            offsets = [back]
        elif kind.presses:
            touch = _xy(obj, obj.top_z)
            depth = values.get("push_depth", 0.0)
            tip = self._arm.tip
            back = max(float(obj.position[2]) + height - obj.top_z - tip, 0.01)

            def points(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
                start = touch - tip * a
                pressed = start + depth * a
                return [start - off * a, pressed, pressed + back_along(a, height)]

            anchor_of = lambda a: touch - tip * a  # noqa: E731
            yaws = [None]
            what = f"the press on the {obj.phrase!r}"
            offsets = [back, back / 2.0]
        else:
            centre = np.array(obj.position, dtype=float)

            def points(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
                return [centre - off * a, centre]

            yaws = [None]
            what = f"the {obj.phrase!r}"
            offsets = [height, height / 2.0, height / 4.0]
        prefer = None
        if run.grounded is not None:
            shown = run.grounded.steps[step.index - 1]
            prefer = (shown.approach, shown.yaw, shown.approach_reason or "As approved.")

        def choose(robot: ReachQuery, needed: PointsFor) -> tuple[ApproachChoice | None, list[str]]:
            return choose_approach(
                robot,
                np.asarray(obj.position, dtype=float),
                needed,
                yaws=yaws,
                offsets=offsets,
                what=what,
                obstructed=obstructed,
                prefer=prefer,
            )

        # grounding's answers serve the execution
        choice, refusals = _choose_plain_first(
            reach_memo(run.scene, self._arm.backend), choose, points, prefer
        )
        if choice is None:
            return refusals
        if kind.presses:
            return choice, anchor_of(choice.vector)
        if "grasp_offset" in values:
            return choice, anchor
        return choice, centre

    def _carry_goal(
        self, run: _Run, step: Step, values: dict[str, float]
    ) -> NDArray[np.float64] | None:
        """Where the held object is carried to (base frame, m): above the destination of the
        step's TRANSPORT_TO (the lift target's centre for pick-and-lift), or ``None`` when it
        was not located."""
        later = [
            s
            for s in run.plan.steps
            if s.index > step.index
            and s.primitive is Primitive.TRANSPORT_TO
            and s.stack_level == step.stack_level
        ]
        if not later or later[0].target is None:
            return None
        dest_step = later[0]
        assert dest_step.target is not None
        located = run.scene.instances(dest_step.target)
        if not located:
            return None
        dest = located[0]
        if run.kind.carries_to_centre:
            return np.array(dest.position, dtype=float)
        clearance = dest_step.stack_level * values.get("stack_clearance", 0.0)
        seat = float(dest.top_z)
        if run.kind.stacks:
            seat = seat_height(dest, run.stacked, run.scene.stack_top)
        return _xy(dest, seat + values["approach_height"] + clearance)


class _PlainLine:
    """A robot's reachability with only the yeses that need no assist (the plain line from
    the current posture); a yes that needs one reads as a no saying so. With ``first_only``,
    the first point of each way in (the one the arm moves to from where it is now) may take
    an assisted yes: ask its questions with the points of :meth:`points` (an assist found
    from here says how the arm gets there from here, not from the point before)."""

    def __init__(self, robot: ReachQuery, *, first_only: bool = False) -> None:
        self._robot = robot
        self._first_only = first_only
        self._first: bytes | None = None

    @property
    def capabilities(self) -> Capabilities:
        """The robot's capabilities."""
        return self._robot.capabilities

    def points(self, points_for: PointsFor) -> PointsFor:
        """``points_for``, noting the first point of the way in it gives."""

        def needed(a: NDArray[np.float64], off: float) -> list[NDArray[np.float64]]:
            found = list(points_for(a, off))
            self._first = _point_key(found[0]) if found else None
            return found

        return needed

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """The robot's answer, a yes only when it needs no assist (or, with ``first_only``,
        for the first point of the way in)."""
        answer = self._robot.reachable(position, yaw=yaw, approach=approach)
        if not (answer.reachable and answer.assist):
            return answer
        if not self._first_only:
            return Reachability(False, f"the arm gets there only {answer.assist}")
        if _point_key(position) == self._first:
            return answer
        return assisted_elsewhere(answer, "the point before")


def _point_key(position: object) -> bytes:
    return np.asarray(position, dtype=np.float64).tobytes()


def _choose_plain_first(
    robot: ReachQuery,
    choose: Callable[[ReachQuery, PointsFor], tuple[ApproachChoice | None, list[str]]],
    points: PointsFor,
    prefer: tuple[tuple[float, float, float] | None, float | None, str] | None,
) -> tuple[ApproachChoice | None, list[str]]:
    """The way in ``choose`` finds when the robot's assisted yeses
    (:attr:`~hammr.backend.Reachability.assist`, e.g. an elbow swivel first) count as no;
    only where none is found that way, the one it finds when the first point of a way in
    (the one the arm moves to from here) may take one, with its reason saying what the arm
    needs. So wherever a way in needs no assist, the choice is the one made without assists;
    the approved way in (``prefer``: approach, yaw, reason) is kept when it still goes that
    way, before another is taken.
    """
    plain, refusals = choose(_PlainLine(robot), points)
    if plain is not None and (prefer is None or _is_preferred(plain, prefer)):
        return plain, refusals
    first = _PlainLine(robot, first_only=True)
    assisted, more = choose(first, first.points(points))
    if assisted is None:  # no plain way in either (the assisted search takes every plain one)
        return None, more
    if plain is not None and not _is_preferred(assisted, prefer):
        return plain, refusals
    if _is_preferred(assisted, prefer):
        return assisted, more
    needs = robot.reachable(
        points(assisted.vector, assisted.offset)[0], yaw=assisted.yaw, approach=assisted.approach
    ).assist
    if needs is None:
        return assisted, more
    reason = f"{assisted.reason.rstrip('.')}; the arm reaches the pre-point only {needs}."
    return replace(assisted, reason=reason), more


def _is_preferred(
    choice: ApproachChoice,
    prefer: tuple[tuple[float, float, float] | None, float | None, str] | None,
) -> bool:
    """Whether ``choice`` is the way in ``prefer`` (approach, yaw, reason) describes."""
    return (
        prefer is not None
        and choice.approach == prefer[0]
        and choice.yaw == prefer[1]
        and choice.reason == prefer[2]
    )


def _after_grasp(
    grasp: NDArray[np.float64],
    approach: NDArray[np.float64],
    values: dict[str, float],
    carry: NDArray[np.float64] | None,
) -> list[NDArray[np.float64]]:
    """Points the tool must reach holding the object, with the grasp's ``approach``: the lift
    (back along the approach), then, when the destination was located, up to the carry height
    above the lift and the carry goal ``carry`` (base frame, m)."""
    lift = grasp + back_along(approach, values.get("lift_height", 0.0))
    if carry is None:
        return [lift]
    return [lift, np.array([lift[0], lift[1], max(carry[2], lift[2])]), carry]
