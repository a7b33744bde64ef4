"""The Motion agent's own look before its first motion: the scene it was handed must be the world.

A caller hands :meth:`~hammr.agents.MotionAgent.execute` a scene, which may be stale: perceived
before a person took a minute to approve, before someone moved a block. The check belongs where
the motion is, so before the first robot action the agent looks for itself: it captures the
cameras as the :class:`~hammr.agents.SensingAgent` does (every frame checked,
:mod:`hammr.backend_checks`) and locates the plan's objects as the
:class:`~hammr.agents.PerceptionAgent` does, with the same detector. Then every object the plan
acts on, as the scene handed shows it and as the sealed grounded plan shows it, must have an
instance of its phrase in the new look within the tolerance (the sealed grounded plan's, else
:data:`hammr.grounded.DEFAULT_TOLERANCE`) and, where the object has a yaw (a round one has
none), turned from the yaw shown by at most :data:`hammr.grounded.DEFAULT_YAW_TOLERANCE`
modulo its footprint's symmetry (a cube's faces repeat every quarter turn,
:mod:`hammr.perception.symmetry`): the grasp yaw approved was chosen for the faces shown.
Otherwise nothing moves. The agent moves in the scene
of its own look. Handed no scene (``execute(approved, None)``), the agent's look is the
perception: it moves in what it sees, still held to the sealed grounded plan when there is one.

What the plan's own steps move later (a block picked up, a stack built) is not this check's
business: it runs once, before the first motion. Base frame, metres.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from hammr.agents.motion.kinds import kind_of
from hammr.agents.motion.results import HaltCause
from hammr.agents.perception import PerceptionAgent, SceneEstimate
from hammr.agents.sensing import SensingAgent, SensingResult
from hammr.backend import Observation, RobotBackend, RobotState, TaskInfo
from hammr.backend_checks import checked_state
from hammr.errors import HammrError, InvalidInputError, PerceptionError
from hammr.grounded import (
    DEFAULT_TOLERANCE,
    DEFAULT_YAW_TOLERANCE,
    GroundedObject,
    GroundedPlan,
)
from hammr.perception.detector import Detector
from hammr.perception.ground import Object3D
from hammr.perception.symmetry import footprint_turn
from hammr.plan import Plan

__all__ = ["Eyes", "Look", "Perceiver", "look_first", "moved_since"]


class Perceiver(Protocol):
    """What locates a plan's objects in frames (a :class:`PerceptionAgent`)."""

    def perceive(
        self,
        observations: Sequence[Observation],
        plan: Plan,
        *,
        task: TaskInfo | None = None,
        state: RobotState | None = None,
    ) -> SceneEstimate: ...


@dataclass(frozen=True)
class Eyes:
    """How the Motion agent looks: the cameras it captures and what perceives in them.

    Build it with :meth:`of`; :meth:`capture` and :meth:`perceive` move nothing.
    """

    sensing: SensingAgent
    perception: Perceiver
    backend: RobotBackend

    @classmethod
    def of(
        cls,
        backend: RobotBackend,
        *,
        perception: Perceiver | None = None,
        detector: Detector | None = None,
        cameras: Sequence[str] | None = None,
    ) -> Eyes:
        """Eyes on ``backend``: ``perception`` as given, else a :class:`PerceptionAgent` with
        ``detector`` (``None``: the embedded colour detector) and the backend's gripper;
        ``cameras`` as :class:`SensingAgent` takes them."""
        if perception is not None and detector is not None:
            raise InvalidInputError("Give perception or detector, not both.")
        if perception is not None and not callable(getattr(perception, "perceive", None)):
            raise InvalidInputError("perception must have perceive() (a PerceptionAgent).")
        if perception is None:
            perception = PerceptionAgent(
                detector, gripper=backend.gripper, capabilities=backend.capabilities
            )
        return cls(SensingAgent(backend, cameras), perception, backend)

    def capture(self, task: TaskInfo | None) -> SensingResult:
        """Capture every camera now (moves nothing).

        Raises:
            BackendError: a frame is malformed; other exceptions of the backend propagate
                unchanged.
        """
        return self.sensing.capture(task)

    def perceive(self, observed: SensingResult, plan: Plan, task: TaskInfo | None) -> SceneEstimate:
        """Locate ``plan``'s objects in the frames ``observed`` (base frame, m), with the robot
        as measured now.

        Raises:
            PerceptionError: an object of the plan is not found.
            BackendError: the measured state is malformed; other exceptions of the backend
                propagate unchanged.
        """
        state = checked_state(self.backend.get_state())
        scene = self.perception.perceive(observed.observations, plan, task=task, state=state)
        if not isinstance(scene, SceneEstimate):
            raise PerceptionError(f"Perception returned {type(scene).__name__}, not a scene.")
        return scene


@dataclass(frozen=True, eq=False)
class Look:
    """What the agent's own look before its first motion saw (``MotionAgent(on_look=...)``).

    Attributes:
        sensed: the frames it captured, or ``None`` when capturing failed.
        scene: the objects it located (base frame, m), or ``None`` when it located nothing
            (``error`` says why).
        error: why nothing moves after this look (an object off the scene approved or not
            found, a backend fault), or ``None`` when the agent moves.
        seconds: wall seconds the look took.
    """

    sensed: SensingResult | None
    scene: SceneEstimate | None
    error: str | None
    seconds: float


def look_first(
    eyes: Eyes,
    plan: Plan,
    handed: SceneEstimate | None,
    grounded: GroundedPlan | None,
    task: TaskInfo | None,
    *,
    log: Callable[..., Any],
    on_look: Callable[[Look | None], object] | None,
) -> tuple[SceneEstimate | None, str | None, HaltCause | None]:
    """The agent's own look before the first motion: ``(scene it saw or None, why nothing
    moves or None, halt cause or None)``; recorded with ``log("looked", ...)`` and told to
    ``on_look`` as it starts (``None``) and ends (its :class:`Look`). Never raises for a
    fault of the backend or of perception: it is the reason nothing moves."""
    if on_look is not None:
        on_look(None)
    t = time.perf_counter()
    sensed = seen = None
    cause: HaltCause | None = None
    try:
        sensed = eyes.capture(task)
        seen = eyes.perceive(sensed, plan, task)
        refused = moved_since(plan, handed, seen, grounded)
    except KeyboardInterrupt:
        refused, cause = "Interrupted: the arm was stopped.", "interrupted"
    except PerceptionError as exc:
        refused = str(exc) if "nothing moves" in str(exc).lower() else f"{exc} Nothing moves."
        cause = "off_plan"
    except Exception as exc:  # a backend's fault or malformed answer: halt, no traceback
        error = str(exc) if isinstance(exc, HammrError) else f"{type(exc).__name__}: {exc}"
        refused, cause = f"The robot backend failed while the agent looked: {error}", "fault"
    else:
        cause = None if refused is None else "off_plan"
    seconds = round(time.perf_counter() - t, 4)
    if cause != "interrupted":
        summary = None if seen is None else seen.summary()
        log("looked", digest=plan.digest, objects=summary, error=refused, seconds=seconds)
    if on_look is not None:
        on_look(Look(sensed, seen, refused, seconds))
    return seen, refused, cause


def moved_since(
    plan: Plan, handed: SceneEstimate | None, seen: SceneEstimate, grounded: GroundedPlan | None
) -> str | None:
    """Why ``seen`` (the agent's own look) does not hold what ``handed`` and ``grounded`` show
    of the objects ``plan`` acts on (a sentence ending in "nothing moves"), or ``None``.

    Each object shown must have an instance of its phrase in ``seen`` within the position
    tolerance (the sealed grounded plan's, else :data:`~hammr.grounded.DEFAULT_TOLERANCE`) and,
    where both have a yaw, turned by at most :data:`~hammr.grounded.DEFAULT_YAW_TOLERANCE`
    modulo its footprint's symmetry (:func:`~hammr.perception.symmetry.footprint_turn`).
    ``handed`` ``None`` (no scene was handed): ``seen`` must hold every phrase the plan acts
    on, and what ``grounded`` shows."""
    tolerance = DEFAULT_TOLERANCE if grounded is None else float(grounded.tolerance)
    shown: list[_Shown] = []
    if grounded is not None:
        shown += [_Shown.sealed(o) for o in grounded.objects]
    if handed is None:
        _acted_on(plan, seen, "The robot's look finds")
    else:
        for phrase, objects in _acted_on(plan, handed, "The scene handed holds"):
            shown += [_Shown.handed(phrase, o) for o in objects]
    again = "; nothing moves. Look again and approve a new plan."
    for one in shown:
        found = seen.objects.get(one.phrase) or ()
        if not found:
            return (
                f"The {one.phrase!r} the plan acts on is no longer located; nothing moves. Look "
                "again and approve a new plan."
            )
        offs = [float(np.linalg.norm(_where(o) - one.where)) for o in found]
        off = min(offs)
        if not off <= tolerance:
            return (
                one.moved.format(off=f"{off * 100:.1f}")
                + f" (the approved tolerance is {tolerance * 100:.1f} cm){again}"
            )
        turns = [one.turn_to(o) for o, d in zip(found, offs, strict=True) if d <= tolerance]
        if all(t is not None and not t <= DEFAULT_YAW_TOLERANCE for t in turns):
            turn = min(t for t in turns if t is not None)
            return (
                one.turned.format(turn=f"{math.degrees(turn):.0f}")
                + f" (the approved yaw tolerance is {math.degrees(DEFAULT_YAW_TOLERANCE):.0f} "
                f"deg){again}"
            )
    return None


@dataclass(frozen=True)
class _Shown:
    """One object as shown to the approver (sealed) or handed, to find again in the look:
    the sentences that say it moved (``{off}`` cm) or turned (``{turn}`` deg), its phrase,
    where it was (base frame, m), its yaw (rad, ``None`` when round) and its extents (m)."""

    moved: str
    turned: str
    phrase: str
    where: np.ndarray
    yaw: float | None
    size: tuple[float, ...]

    @classmethod
    def sealed(cls, o: GroundedObject) -> _Shown:
        since = "since the plan was approved"
        return cls(
            f"The {o.key} has moved {{off}} cm {since}",
            f"The {o.key} has turned {{turn}} deg {since}",
            o.phrase,
            _at(o),
            o.yaw,
            tuple(o.size),
        )

    @classmethod
    def handed(cls, phrase: str, o: Object3D) -> _Shown:
        return cls(
            f"The {phrase!r} of the scene handed is {{off}} cm from where the robot sees it now",
            f"The {phrase!r} of the scene handed is turned {{turn}} deg from how the robot sees "
            "it now",
            phrase,
            _where(o),
            _yaw(o),
            _size(o),
        )

    def turn_to(self, seen: Object3D) -> float | None:
        """How far (rad) ``seen`` is turned from this, modulo its symmetry; ``None`` when
        either is round."""
        return footprint_turn(seen.kind, self.yaw, self.size, _yaw(seen), _size(seen))


def _acted_on(
    plan: Plan, scene: SceneEstimate, which: str
) -> list[tuple[str, tuple[Object3D, ...]]]:
    """Per phrase a step of ``plan`` acts on, the instances of ``scene`` it may act on: every
    block of a stack's ``count``, else the first. A phrase ``scene`` lacks is refused, in a
    sentence that begins with ``which`` ("The scene handed holds")."""
    phrases = list(dict.fromkeys(s.target for s in plan.steps if s.target is not None))
    out = []
    for phrase in phrases:
        instances = scene.objects.get(phrase) or ()
        if not instances:
            raise PerceptionError(f"{which} no {phrase!r}, which the plan acts on; nothing moves.")
        stacked = kind_of(plan).stacks and phrase in plan.objects
        out.append((phrase, tuple(instances[: plan.count] if stacked else instances[:1])))
    return out


def _at(obj: GroundedObject) -> np.ndarray:
    return np.asarray(obj.position, dtype=float)


def _yaw(obj: Object3D) -> float | None:
    if obj.yaw is None:
        return None
    yaw = float(obj.yaw)
    if not math.isfinite(yaw):
        raise PerceptionError(f"{obj.phrase!r} has no finite yaw; nothing moves.")
    return yaw


def _size(obj: Object3D) -> tuple[float, ...]:
    size = np.asarray(obj.size, dtype=float).reshape(-1)
    if size.shape[0] < 2 or not np.all(np.isfinite(size[:2])):
        raise PerceptionError(f"{obj.phrase!r} has no finite footprint; nothing moves.")
    return tuple(float(v) for v in size)


def _where(obj: Object3D) -> np.ndarray:
    position = np.asarray(obj.position, dtype=float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise PerceptionError(f"{obj.phrase!r} has no finite position; nothing moves.")
    return position
