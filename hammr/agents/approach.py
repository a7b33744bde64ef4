"""How the tool comes at an object: straight down where the arm can, tilted where it must.

Everything is in the robot base frame (x forward, y left, z up), metres and radians. An
**approach** is the tool's approach direction (a unit vector from the wrist towards the
fingertips; straight down is ``(0, 0, -1)``), as :meth:`hammr.backend.RobotBackend.move_to_position`
takes it. A tilted approach leans in the vertical plane perpendicular to the finger-opening
axis, so that the fingers still close horizontally across the object; it leans **away from
the base** at the far edge of reach (the wrist stays nearer the base than the fingertips) and
**towards the base** close to it (the wrist stays further out).

The choice asks the robot, never a model of it: each candidate (yaw, approach, how far back
along the approach the tool starts) is accepted when ``backend.reachable`` says yes for every
point the step sequence needs. Candidates come in this order: straight down (for each
allowed yaw; with each pre-point distance in turn), then tilts of 8 to 45 degrees (at
most ``capabilities.max_tilt``) leaning the natural way first, and last of all the tilts
that lean sideways (a finger axis pointing at the base leans across the radial direction,
which gains the arm less reach: tried only when every lean in or out is refused). A backend
whose ``capabilities.approach`` is ``"down"`` gets only straight-down candidates, and yaws are
kept inside ``capabilities.yaw_range`` (a fixed wrist, ``None``, gets no yaw at all).

The robot is asked each question once per measured state (:func:`reach_memo`): grounding a
plan before approval and executing it after ask the same points from the same posture, and
the second time is answered by the first.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from hammr.agents.grasp import fit_yaw
from hammr.backend import Capabilities, GripperGeometry, Reachability, RobotBackend, RobotState
from hammr.backend_checks import checked_reachability

__all__ = [
    "POSTURE_SLACK",
    "TILTS",
    "ApproachChoice",
    "ReachQuery",
    "allowed_yaws",
    "assisted_elsewhere",
    "choose_approach",
    "hand_obstructions",
    "lean_vector",
    "reach_memo",
    "tool_frame",
]

TILTS: tuple[float, ...] = tuple(math.radians(d) for d in (8.0, 15.0, 22.0, 30.0, 38.0, 45.0))
"""Tilts tried after straight down, radians (capped by ``capabilities.max_tilt``)."""
_NEAR = 0.45
"""Horizontal distance from the base axis (m) under which a tilt leans towards the base first."""

Lean = Literal["down", "towards the base", "away from the base", "sideways"]
_SIDEWAYS = 0.3
"""A lean whose horizontal direction's component along the base's radial direction is below
this (cosine; the lean is more than about 73 degrees off radial) leans sideways."""
PointsFor = Callable[[NDArray[np.float64], float], Sequence[NDArray[np.float64]]]
"""(approach unit vector, pre-point distance along it in m) -> points that must be reachable."""


class ReachQuery(Protocol):
    """What the approach choice asks of a robot: its capabilities and reachability."""

    @property
    def capabilities(self) -> Capabilities:
        """The robot's capabilities."""
        ...

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """Whether the tool can move from where it is to ``position`` (base frame, m)."""
        ...


POSTURE_SLACK = 1e-9
"""m (tool position, gripper opening) or rad (joint angles, tool rotation entries, yaw): how
far two measured postures may differ and still count as one for :func:`reach_memo`. A
nanometre is far below anything a reachability answer turns on, and above the rounding by
which a simulated arm holding still drifts (1e-14 while its gripper opens)."""


class _Memo:
    """``backend.reachable`` answers for one measured posture (see :func:`reach_memo`)."""

    def __init__(self, backend: RobotBackend) -> None:
        self.backend = backend  # held: ``id(backend)`` keys this memo while its scope lives
        self.posture: tuple[NDArray[np.float64], bool] | None = None
        self.answers: dict[tuple[object, ...], Reachability] = {}


_MEMOS: weakref.WeakKeyDictionary[object, dict[int, _Memo]] = weakref.WeakKeyDictionary()
_MEMO_LOCK = threading.Lock()


def _posture(state: object) -> tuple[NDArray[np.float64], bool] | None:
    """The measured posture of a :class:`RobotState` as one vector (tool position, rotation,
    yaw, joint angles, gripper opening) and whether it holds something; ``None`` when there
    is no such state or a value is not finite."""
    if not isinstance(state, RobotState):
        return None
    try:
        parts = [
            np.asarray(a, dtype=np.float64).reshape(-1)
            for a in (
                state.tool_position,
                state.tool_rotation,
                [state.tool_yaw],
                state.joint_positions,
                [state.gripper_opening],
            )
        ]
    except (TypeError, ValueError):
        return None
    vector = np.concatenate(parts)
    if not np.all(np.isfinite(vector)):
        return None
    return vector, bool(state.holding)


def _same_posture(
    a: tuple[NDArray[np.float64], bool] | None, b: tuple[NDArray[np.float64], bool]
) -> bool:
    return (
        a is not None
        and a[1] == b[1]
        and a[0].shape == b[0].shape
        and bool(np.all(np.abs(a[0] - b[0]) <= POSTURE_SLACK))
    )


def _query_key(position: object, yaw: object, approach: object) -> tuple[object, ...] | None:
    """The exact question (point, yaw, approach), or ``None`` when it is malformed (the
    backend is then asked directly, and refuses it itself)."""
    try:
        point = np.asarray(position, dtype=np.float64)
        turn = None if yaw is None else float(yaw)  # type: ignore[arg-type]
        way = None if approach is None else tuple(float(v) for v in approach)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        return None
    values = [*point.reshape(-1).tolist(), *([] if turn is None else [turn]), *(way or ())]
    if point.shape != (3,) or not all(math.isfinite(v) for v in values):
        return None
    return (point.tobytes(), turn, way)


class _Remembering:
    """A robot's capabilities and its reachability answers, each question asked once."""

    def __init__(self, backend: RobotBackend, memo: _Memo | None) -> None:
        self._backend = backend
        self._memo = memo

    @property
    def capabilities(self) -> Capabilities:
        """The robot's capabilities."""
        return self._backend.capabilities

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """The robot's answer, asked once for this question in this state.

        Raises:
            BackendError: the answer is malformed (never read as a yes, never remembered).
        """
        key = None if self._memo is None else _query_key(position, yaw, approach)
        if key is None or self._memo is None:
            return checked_reachability(
                self._backend.reachable(position, yaw=yaw, approach=approach)
            )
        with _MEMO_LOCK:
            answer = self._memo.answers.get(key)
        if answer is None:
            answer = checked_reachability(
                self._backend.reachable(position, yaw=yaw, approach=approach)
            )
            with _MEMO_LOCK:
                self._memo.answers[key] = answer
        return answer


def reach_memo(scope: object, backend: RobotBackend) -> ReachQuery:
    """``backend``'s capabilities and ``reachable``, each question asked once per posture.

    A reachability answer (:meth:`~hammr.backend.RobotBackend.reachable`: can the tool take
    this pose from where it is) depends on the question (point, yaw, approach) and on the
    robot's posture. Grounding a plan before approval and executing it after ask the same
    questions from the same posture when the arm has not moved in between (opening a gripper
    that is already open moves nothing); the memo answers the second time from the first.

    Answers are kept while ``scope`` lives (the scene estimate both work in: a new look, or a
    new episode, starts afresh), for ``backend``, and for one measured posture: the tool's
    position and rotation, the joint angles and the gripper opening of ``backend.get_state()``
    must be within :data:`POSTURE_SLACK` of what they were when the answers were given, and
    ``holding`` the same; a robot that moved is asked anew. Only the latest posture's answers
    are kept. A backend whose state cannot be measured, or a scope that cannot be referenced
    weakly, is asked every time.
    """
    try:
        posture = _posture(backend.get_state())
    except Exception:  # the caller meets the fault itself when it asks for the state
        posture = None
    if posture is None:
        return _Remembering(backend, None)
    with _MEMO_LOCK:
        try:
            per_backend = _MEMOS.setdefault(scope, {})
        except TypeError:  # no weak reference to this scope: remember nothing
            return _Remembering(backend, None)
        memo = per_backend.get(id(backend))
        if memo is None or memo.backend is not backend:
            memo = per_backend[id(backend)] = _Memo(backend)
        if not _same_posture(memo.posture, posture):  # elsewhere now: only the latest kept
            memo.posture, memo.answers = posture, {}
    return _Remembering(backend, memo)


@dataclass(frozen=True)
class ApproachChoice:
    """The chosen way in, and why.

    Attributes:
        approach: unit approach vector (base frame), ``None`` for straight down.
        yaw: finger-opening axis yaw, rad, or ``None`` (keep the current one / fixed wrist).
        tilt: angle from straight down, rad.
        lean: ``"down"``, ``"towards the base"`` or ``"away from the base"``.
        offset: how far back along the approach the tool starts, m.
        reason: a sentence for the operator and the audit log.
    """

    approach: tuple[float, float, float] | None
    yaw: float | None
    tilt: float
    lean: Lean
    offset: float
    reason: str

    @property
    def vector(self) -> NDArray[np.float64]:
        """The approach as an array (straight down when ``approach`` is ``None``)."""
        return np.array(self.approach if self.approach is not None else (0.0, 0.0, -1.0))

    def to_dict(self) -> dict[str, Any]:
        """Plain data for logs and outcomes."""
        return {
            "approach": None if self.approach is None else [round(v, 4) for v in self.approach],
            "yaw": None if self.yaw is None else round(self.yaw, 4),
            "tilt_deg": round(math.degrees(self.tilt), 1),
            "lean": self.lean,
            "offset": round(self.offset, 4),
            "reason": self.reason,
        }


def lean_vector(direction: NDArray[np.float64], tilt: float) -> tuple[float, float, float]:
    """Unit approach tilted ``tilt`` rad from straight down, leaning along the horizontal
    ``direction`` (``(2,)`` or ``(3,)``, base frame; normalised here)."""
    h = np.asarray(direction, dtype=float)[:2]
    h = h / float(np.linalg.norm(h))
    s, c = math.sin(tilt), math.cos(tilt)
    return (float(h[0] * s), float(h[1] * s), -c)


def tool_frame(yaw: float, approach: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(3, 3)`` tool orientation (columns x = finger-opening axis, y, z = approach; base
    frame) of the protocol's convention: x is perpendicular to the approach with its horizontal
    part along ``(cos yaw, sin yaw)``. ``approach`` must not be horizontal."""
    a = np.asarray(approach, dtype=float)
    d = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = d - float(d @ a) / float(a[2]) * np.array([0.0, 0.0, 1.0])
    x /= float(np.linalg.norm(x))
    return np.column_stack([x, np.cross(a, x), a])


def hand_obstructions(
    points: NDArray[np.float64],
    grasp: NDArray[np.float64],
    frame: NDArray[np.float64],
    gripper: GripperGeometry,
    *,
    margin: float = 0.003,
) -> int:
    """How many measured points (``(N, 3)``, base frame, m) the open hand would meet coming
    along its approach to the grasp pose (tool centre ``grasp``, orientation ``frame``).

    In the tool frame (x across the fingers, z along the approach, origin at the tool centre):
    a finger sweeps the column beside the object, ``max_opening / 2 <= |x| <= max_opening / 2
    + finger_depth`` and ``|y| < finger_width / 2``, everywhere short of its tip; the hand
    sweeps ``|x| < hand_half_length``, ``|y| < hand_half_width`` behind ``hand_clearance``.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        return 0
    local = (pts - np.asarray(grasp, dtype=float)) @ np.asarray(frame, dtype=float)
    ax, ay, z = np.abs(local[:, 0]), np.abs(local[:, 1]), local[:, 2]
    inner = gripper.max_opening / 2.0
    finger = (
        (ay < gripper.finger_width / 2.0 + margin)
        & (ax >= inner - margin)
        & (ax <= inner + gripper.finger_depth + margin)
        & (z < gripper.tip_offset - margin)
    )
    hand = (
        (ax < gripper.hand_half_length + margin)
        & (ay < gripper.hand_half_width + margin)
        & (z < -gripper.hand_clearance + margin)
    )
    return int(np.count_nonzero(finger) + np.count_nonzero(hand))


def assisted_elsewhere(answer: Reachability, before: str) -> Reachability:
    """The no for an assisted yes (``answer.assist``) to a point the arm reaches only after
    ``before`` (e.g. ``"the point before"``): the assist was found from where the arm is now,
    which says nothing of the move from there."""
    return Reachability(
        False,
        f"from here the arm gets there only {answer.assist}, which says nothing of the move "
        f"from {before}",
    )


def allowed_yaws(yaws: Sequence[float | None], caps: Capabilities) -> list[float | None]:
    """``yaws`` (rad, a two-finger grasp repeats every pi) moved into ``caps.yaw_range``.

    Each is turned by the multiple of pi that lands it in the range (:func:`fit_yaw`); one that
    no turn lands there is dropped. A fixed wrist (``yaw_range`` ``None``) allows only ``None``.
    """
    if caps.yaw_range is None:
        return [None]
    out: list[float | None] = []
    for yaw in yaws:
        turned = None if yaw is None else fit_yaw(yaw, caps.yaw_range)
        if yaw is None or turned is not None:
            out.append(turned)
    return out


def _lean(direction: NDArray[np.float64], radial: NDArray[np.float64]) -> Lean:
    """How a lean along the horizontal ``direction`` goes relative to the unit ``radial``
    direction from the base axis to the object (both ``(2,)``, base frame)."""
    h = np.asarray(direction, dtype=float)[:2]
    along = float(h @ radial) / max(float(np.linalg.norm(h)), 1e-12)
    if abs(along) < _SIDEWAYS:
        return "sideways"
    return "away from the base" if along > 0 else "towards the base"


def _tilts(caps: Capabilities) -> list[float]:
    if caps.approach != "any":
        return []
    tilts = [t for t in TILTS if t <= caps.max_tilt + 1e-9]
    if caps.max_tilt > 1e-6 and (not tilts or tilts[-1] < caps.max_tilt - 1e-6):
        tilts.append(min(caps.max_tilt, TILTS[-1]))
    return sorted(set(tilts))


def choose_approach(
    backend: ReachQuery,
    position: NDArray[np.float64],
    points_for: PointsFor,
    *,
    yaws: Sequence[float | None],
    offsets: Sequence[float],
    what: str,
    obstructed: Callable[[NDArray[np.float64], float | None], int] | None = None,
    prefer: tuple[tuple[float, float, float] | None, float | None, str] | None = None,
) -> tuple[ApproachChoice | None, list[str]]:
    """The first candidate way in whose every needed point the robot says it reaches.

    Args:
        backend: the robot (only ``capabilities`` and ``reachable`` are used; nothing moves).
        position: ``(3,)`` the object's position (base frame, m); sets the lean's direction.
        points_for: the points to check for an approach vector and a pre-point distance.
        yaws: candidate finger yaws (rad) in order of preference, ``None`` for any.
        offsets: candidate pre-point distances (m), longest (preferred) first.
        what: the step's purpose for the reason, e.g. ``"the grasp of the 'red cube'"``.
        obstructed: for a tilted candidate (approach vector, yaw), how many measured points
            the hand would meet (see :func:`hand_obstructions`); candidates that meet any are
            refused. ``None`` checks nothing.
        prefer: ``(approach, yaw, reason)`` of a choice made earlier (the one an operator
            approved), tried first with its reason kept.

    Returns:
        ``(choice, refusals)``: the choice (``None`` when no candidate works) and the
        robot's reasons for the candidates it refused, in order.
    """
    caps = backend.capabilities
    yaw_options = allowed_yaws(yaws, caps) or [None]
    radial = np.array([float(position[0]), float(position[1])])
    r = float(np.linalg.norm(radial))
    if r < 1e-6:
        radial, r = np.array([1.0, 0.0]), 0.0
    radial = radial / float(np.linalg.norm(radial))
    refusals: list[str] = []

    def works(
        vector: NDArray[np.float64], yaw: float | None, offset: float
    ) -> tuple[bool, str | None]:
        approach = None if vector[2] <= -1.0 + 1e-12 else tuple(float(v) for v in vector)
        for point in points_for(vector, offset):
            answer = backend.reachable(point, yaw=yaw, approach=approach)  # type: ignore[arg-type]
            if not answer.reachable:
                return False, answer.reason
        return True, None

    down = np.array([0.0, 0.0, -1.0])
    if prefer is not None:
        shown, shown_yaw, shown_reason = prefer
        vector = down if shown is None else np.asarray(shown, dtype=float)
        shown_tilt = math.acos(max(-1.0, min(1.0, -float(vector[2]))))
        shown_lean: Lean = "down" if shown is None else _lean(vector[:2], radial)
        for offset in offsets:
            ok, why = works(vector, shown_yaw, offset)
            if ok:
                choice = ApproachChoice(
                    shown, shown_yaw, shown_tilt, shown_lean, offset, shown_reason
                )
                return choice, refusals
            refusals.append(f"as approved: {why}")
    first_refusal: str | None = None
    for offset in offsets:
        for yaw in yaw_options:
            ok, why = works(down, yaw, offset)
            if ok:
                lowered = offset < offsets[0] - 1e-9
                reason = f"Straight down onto {what}: the arm reaches every point pointing down"
                if lowered:
                    reason += (
                        f", starting {offset * 100:.0f} cm back instead of "
                        f"{offsets[0] * 100:.0f} cm (further back is out of reach: "
                        f"{first_refusal})"
                    )
                choice = ApproachChoice(None, yaw, 0.0, "down", offset, reason + ".")
                return choice, refusals
            refusals.append(f"down: {why}")
            first_refusal = first_refusal or why

    def tilted(tilt: float, yaw: float | None, h: NDArray[np.float64]) -> ApproachChoice | None:
        """The candidate leaning along ``h`` at ``tilt``, if the robot reaches it (else its
        refusals are recorded)."""
        lean = _lean(h, radial)
        vector = np.array(lean_vector(h, tilt))
        if obstructed is not None:
            hits = obstructed(vector, yaw)
            if hits:
                refusals.append(
                    f"tilt {math.degrees(tilt):.0f} deg {lean}: the hand would meet "
                    f"{hits} measured points of the objects around"
                )
                return None
        for offset in offsets:
            ok, why = works(vector, yaw, offset)
            if ok:
                reason = (
                    f"Tilted {math.degrees(tilt):.0f} deg, leaning {lean}, onto {what}: "
                    f"pointing straight down is out of reach ({first_refusal})"
                )
                unit = (float(vector[0]), float(vector[1]), float(vector[2]))
                return ApproachChoice(unit, yaw, tilt, lean, offset, reason + ".")
            refusals.append(f"tilt {math.degrees(tilt):.0f} deg {lean}: {why}")
        return None

    natural = -1.0 if r < _NEAR else 1.0
    sideways: list[tuple[float, float | None, NDArray[np.float64]]] = []
    for tilt in _tilts(caps):
        for sign in (natural, -natural):
            for yaw in yaw_options:
                if yaw is None:
                    h = sign * radial
                else:
                    # lean in the plane perpendicular to the finger axis, on the side of the lean
                    perp = np.array([-math.sin(yaw), math.cos(yaw)])
                    h = perp if float(perp @ radial) * sign >= 0 else -perp
                    if _lean(h, radial) == "sideways":
                        sideways.append((tilt, yaw, h))  # tried once every in or out lean fails
                        continue
                found = tilted(tilt, yaw, h)
                if found is not None:
                    return found, refusals
    for tilt, yaw, h in sideways:
        found = tilted(tilt, yaw, h)
        if found is not None:
            return found, refusals
    return None, refusals
