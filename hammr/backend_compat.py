"""Old (protocol version 1) backends, wrapped so that hammr's agents can drive them.

A version-1 backend has ``load_task``, ``cameras``, ``get_camera_observation``,
``move_to_position(position, *, yaw, speed)``, ``control_gripper``, ``get_state``, and often
``tip_offset`` and ``task_success``; it lacks ``gripper``, ``capabilities``, ``stop``,
``reachable`` and ``task_variations``. :func:`adapt` fills what it safely can:

* ``capabilities``: the backend's own, else a top-down tool with any wrist yaw
  (:class:`hammr.backend.Capabilities` defaults): every version-1 backend moved a downward tool.
* ``gripper``: the backend's own, else the :class:`GripperGeometry` the caller passes; without
  either :func:`adapt` refuses (InvalidInputError), since grasps cannot be chosen safely for a
  gripper of unknown size.
* ``stop()``: forwarded when the backend has one; otherwise the adapter says so once when it is
  made (a warning through :mod:`logging` and a ``backend_adapted`` audit record) and again on
  every call (warning and ``stop_unavailable`` record); it is never silently a no-op.
* ``reachable()``: forwarded when present; otherwise the pose's form is checked (three finite
  numbers, a straight-down approach) and the answer is "reachable" with the note that the backend
  cannot tell: a move outside reach then fails when tried, as with version 1.
* ``task_variations()``: forwarded when present, else ``()`` (run() then chooses none).
* ``move_to_position(..., approach=...)``: an approach other than straight down is refused with
  InvalidInputError; the call is forwarded without ``approach``.
* ``task_success`` (a version-1 scorer) is not part of the protocol: it is offered as
  :attr:`VersionOneAdapter.scorer` for an evaluation, never to agents.

A version-2 backend is returned unchanged. An object that is no backend at all raises
InvalidInputError naming what it lacks. A backend whose own answers about itself are malformed
(a ``protocol_version`` that is no positive integer, capabilities
:func:`hammr.backend_checks.checked_capabilities` refuses) raises BackendError: its fault, which
:func:`hammr.pipeline.run` records and ends in a failed episode.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from numbers import Real
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from hammr.audit import AuditLog
from hammr.backend import (
    DOWN,
    PROTOCOL_VERSION,
    Capabilities,
    GripperGeometry,
    MoveResult,
    Reachability,
    RobotBackend,
    Scorer,
)
from hammr.backend_checks import checked_capabilities, checked_reachability
from hammr.backend_view import ForwardingBackend
from hammr.errors import BackendError, InvalidInputError

__all__ = ["REQUIRED_V1", "REQUIRED_V2", "VersionOneAdapter", "adapt"]

logger = logging.getLogger(__name__)

REQUIRED_V1: tuple[str, ...] = (
    "load_task",
    "cameras",
    "get_camera_observation",
    "move_to_position",
    "control_gripper",
    "get_state",
)
"""Methods every backend has had since version 1."""
REQUIRED_V2: tuple[str, ...] = (
    *REQUIRED_V1,
    "protocol_version",
    "gripper",
    "capabilities",
    "task_variations",
    "reachable",
    "stop",
)
"""Members a version-2 backend has."""


_METHODS = frozenset((*REQUIRED_V1, "task_variations", "reachable", "stop"))


def _missing(backend: object, names: tuple[str, ...]) -> list[str]:
    missing = []
    for name in names:
        try:
            value = getattr(backend, name)
        except Exception:  # a property that raises counts as absent
            missing.append(name)
            continue
        if name in _METHODS and not callable(value):
            missing.append(name)
    return missing


def _version(backend: object) -> int:
    try:
        version = getattr(backend, "protocol_version", 1)
    except Exception:
        version = 1
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise BackendError(
            f"{type(backend).__name__} states protocol_version {version!r}, not a positive "
            f"integer; this hammr speaks version {PROTOCOL_VERSION}. Fix the backend's "
            "protocol_version (an int, or leave it out for version 1). Nothing moved."
        )
    return version


def _capabilities(backend: object) -> Capabilities:
    try:
        caps = backend.capabilities  # type: ignore[attr-defined]
    except Exception as exc:
        raise BackendError(
            f"{type(backend).__name__}'s capabilities failed: {type(exc).__name__}: {exc}. "
            "Fix the backend's capabilities. Nothing moved."
        ) from None
    return checked_capabilities(caps)


def adapt(
    backend: object,
    *,
    gripper: GripperGeometry | None = None,
    audit: AuditLog | None = None,
) -> RobotBackend:
    """``backend`` as a version-2 :class:`RobotBackend` (unchanged when it already is one).

    Args:
        backend: a robot backend of protocol version 1 or 2.
        gripper: the gripper's geometry, for a version-1 backend that cannot say it.
        audit: where to record that (and how) the backend was adapted.

    Raises:
        InvalidInputError: ``backend`` is no backend (it lacks a protocol method), speaks a
            newer protocol than this hammr, claims version 2 but lacks a member, or is a
            version-1 backend of unknown gripper and no ``gripper`` was passed.
        BackendError: ``backend`` is a backend (it has the protocol's methods) whose own
            answers are malformed: a ``protocol_version`` that is no positive integer, or
            capabilities that :func:`hammr.backend_checks.checked_capabilities` refuses (a
            ``position_tolerance`` wider than it may state, too). That is the backend's
            fault, not the caller's.
    """
    if isinstance(backend, VersionOneAdapter):
        return backend
    lacking = _missing(backend, REQUIRED_V1)
    if lacking:
        raise InvalidInputError(
            f"{type(backend).__name__} is not a robot backend: it lacks "
            f"{', '.join(lacking)}. Implement hammr.backend.RobotBackend (docs/backends.md)."
        )
    version = _version(backend)
    if version > PROTOCOL_VERSION:
        raise InvalidInputError(
            f"{type(backend).__name__} speaks RobotBackend protocol version {version}; this "
            f"hammr speaks up to {PROTOCOL_VERSION}. Upgrade hammr."
        )
    if version == PROTOCOL_VERSION:
        lacking = _missing(backend, REQUIRED_V2)
        if lacking:
            raise InvalidInputError(
                f"{type(backend).__name__} says it speaks protocol version {version} but lacks "
                f"{', '.join(lacking)}; implement them or leave protocol_version out (version 1)."
            )
        _capabilities(backend)
        return cast(RobotBackend, backend)
    adapted = VersionOneAdapter(backend, gripper=gripper, audit=audit)
    checked_capabilities(adapted.capabilities)
    return adapted


class VersionOneAdapter(ForwardingBackend):
    """A version-1 backend speaking protocol version 2 (see the module docstring).

    Attributes:
        inner: the wrapped backend.
        adapted_from: the protocol version of ``inner`` (1).
        notes: what the adapter filled in, one sentence each.
        can_stop: whether ``inner`` has a ``stop()`` of its own.
    """

    adapted_from = 1

    def __init__(
        self,
        inner: Any,
        *,
        gripper: GripperGeometry | None = None,
        audit: AuditLog | None = None,
    ) -> None:
        self.inner = inner
        self._audit = audit
        self.notes: list[str] = []
        own = getattr(inner, "gripper", None)
        if isinstance(own, GripperGeometry):
            self._gripper = own
        elif gripper is not None:
            if not isinstance(gripper, GripperGeometry):
                raise InvalidInputError(
                    f"gripper must be a hammr.backend.GripperGeometry, got {gripper!r}."
                )
            self._gripper = gripper
            self.notes.append("gripper geometry given by the caller")
        else:
            raise InvalidInputError(
                f"{type(inner).__name__} (protocol version 1) does not say what gripper it has, "
                "so grasps cannot be chosen safely. Pass adapt(backend, gripper="
                "GripperGeometry(...)) with its maximum opening, finger sizes and tip offset, "
                "or give the backend a `gripper` property."
            )
        caps = getattr(inner, "capabilities", None)
        if isinstance(caps, Capabilities):
            self._capabilities = caps
        else:
            self._capabilities = Capabilities()
            self.notes.append("capabilities default to a top-down tool with any wrist yaw")
        self.can_stop = callable(getattr(inner, "stop", None))
        if not self.can_stop:
            self.notes.append("the backend has no stop(): stop() cannot halt a move")
        if not callable(getattr(inner, "reachable", None)):
            self.notes.append("the backend cannot tell reachability; moves are tried")
        if not callable(getattr(inner, "task_variations", None)):
            self.notes.append("the backend lists no task variations")
        if not self.can_stop:
            logger.warning(
                "%s (protocol version 1) has no stop(): hammr cannot halt its moves.",
                type(inner).__name__,
            )
        if audit is not None:
            audit.record(
                "backend_adapted",
                backend=type(inner).__name__,
                adapted_from=self.adapted_from,
                to=PROTOCOL_VERSION,
                notes=list(self.notes),
            )

    def _forwarded(self) -> RobotBackend:
        return cast(RobotBackend, self.inner)

    # --- what the adapter fills in -----------------------------------------------------
    @property
    def protocol_version(self) -> int:
        """The version spoken through the adapter (:data:`PROTOCOL_VERSION`)."""
        return PROTOCOL_VERSION

    @property
    def gripper(self) -> GripperGeometry:
        """The backend's or the caller's gripper geometry."""
        return self._gripper

    @property
    def capabilities(self) -> Capabilities:
        """The backend's capabilities, else a top-down tool with any wrist yaw."""
        return self._capabilities

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        """The backend's variations of task ``name``, else ``()``."""
        own = getattr(self.inner, "task_variations", None)
        return tuple(own(name)) if callable(own) else ()

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """The backend's answer (checked: a malformed one is a BackendError), else the pose's
        form checked and ``reachable`` (the backend cannot tell; a move outside reach fails
        when tried)."""
        own = getattr(self.inner, "reachable", None)
        if callable(own):
            return checked_reachability(own(position, yaw=yaw, approach=approach))
        _check_pose(position, yaw, approach)
        return Reachability(True)

    def stop(self) -> None:
        """The backend's stop(); without one, a warning and an audit record (never silent)."""
        own = getattr(self.inner, "stop", None)
        if callable(own):
            own()
            return
        logger.warning(
            "stop() asked, but %s has no stop(): the move in progress cannot be halted.",
            type(self.inner).__name__,
        )
        if self._audit is not None:
            self._audit.record("stop_unavailable", backend=type(self.inner).__name__)

    @property
    def scorer(self) -> Scorer | None:
        """The backend's own ``task_success`` as a Scorer (for an evaluation), or ``None``."""
        score = getattr(self.inner, "task_success", None)
        return _Scorer(score) if callable(score) else None

    # --- load_task, cameras, frames, control_gripper, get_state: ForwardingBackend's ------
    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """Forwarded without ``approach``; any approach but straight down is refused."""
        _check_approach(approach)
        result: MoveResult = self.inner.move_to_position(position, yaw=yaw, speed=speed)
        return result


class _Scorer:
    def __init__(self, score: Any) -> None:
        self._score = score

    def task_success(self) -> bool:
        return bool(self._score())


def _check_approach(approach: object) -> None:
    if approach is None:
        return
    try:
        value = tuple(float(a) for a in approach)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        value = ()
    if value != DOWN:
        raise InvalidInputError(
            f"This backend (protocol version 1) moves a downward tool only; approach must be "
            f"None or {DOWN}, got {approach!r}."
        )


def _check_pose(position: object, yaw: object, approach: object) -> None:
    try:
        raw = np.asarray(position, dtype=float)
    except (TypeError, ValueError):
        raw = np.asarray([np.nan])
    if raw.shape != (3,) or not np.all(np.isfinite(raw)):
        raise InvalidInputError(
            f"position must be three finite numbers (x, y, z) in metres, got {position!r}."
        )
    if yaw is not None and (
        isinstance(yaw, bool) or not isinstance(yaw, Real) or not math.isfinite(float(yaw))
    ):
        raise InvalidInputError(f"yaw must be None or a finite angle in radians, got {yaw!r}.")
    _check_approach(approach)
