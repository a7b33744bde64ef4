"""Recovery after a halt: a new, small plan that needs its own approval.

After a stop or a fault the arm stays where it stopped; hammr never moves on its own. What it can
do is *offer* a recovery: rise straight up by a clearance, travel level to above a safe place (by
default where the tool was when the episode began), and open the gripper there. A
:class:`RecoveryPlan` is derived from those three facts only (:func:`propose_recovery`); one whose
waypoints are anything else is refused. :func:`approve_recovery` asks an approver (the same kind of
callable as for plans: it is shown ``recovery.to_text()``) and seals the approved recovery;
:meth:`hammr.agents.MotionAgent.recover` runs only a sealed one, and only once: it takes the
approval (:func:`take_recovery`) when it starts, and a second run of it is refused.

Frames and units: robot base frame, metres, metres per second.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
import weakref
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn, final

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hammr.approval.decision import approver_failed, valid_decision
from hammr.approval.once import Uses
from hammr.errors import ApprovalError, InvalidInputError
from hammr.grounded import Vec3

if TYPE_CHECKING:
    from hammr.audit import AuditLog

__all__ = [
    "ApprovedRecovery",
    "RecoveryPlan",
    "approve_recovery",
    "propose_recovery",
    "require_recovery",
    "take_recovery",
]

_KEY = secrets.token_bytes(32)


class RecoveryPlan(BaseModel):
    """Rise, carry over a safe place, open the gripper: offered after a halt, never run unasked.

    Attributes:
        from_digest: digest of the plan that halted.
        reason: why it halted.
        start: the tool's measured position when the recovery was proposed, m.
        safe: the safe place the gripper is opened above, m (its height is the least height).
        clearance: how far the tool first rises straight up, m.
        speed: the tool speed of every move, m/s.
        waypoints: the tool positions in order, derived from the above (straight up, then level
            to above the safe place).
        open_gripper: open the gripper at the last waypoint.
        digest: SHA-256 hex of every field but ``digest``.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    from_digest: str = Field(pattern=r"^[0-9a-f]{64}$")
    reason: str = Field(min_length=1, max_length=2000)
    start: Vec3
    safe: Vec3
    clearance: float = Field(ge=0.0, le=0.5, allow_inf_nan=False)
    speed: float = Field(gt=0.0, le=0.5, allow_inf_nan=False)
    waypoints: tuple[Vec3, ...]
    open_gripper: bool = True
    digest: str = Field(default="", pattern=r"^([0-9a-f]{64})?$")

    @model_validator(mode="after")
    def _check(self) -> RecoveryPlan:
        if self.waypoints != _waypoints(self.start, self.safe, self.clearance):
            raise ValueError(
                "the waypoints are not the ones derived from start, safe place and clearance"
            )
        actual = self.compute_digest()
        if not self.digest:
            object.__setattr__(self, "digest", actual)
        elif self.digest != actual:
            raise ValueError("digest does not match the recovery's content")
        return self

    def compute_digest(self) -> str:
        """SHA-256 hex of the content (all but ``digest``)."""
        blob = json.dumps(
            self.model_dump(mode="json", exclude={"digest"}), sort_keys=True, separators=(",", ":")
        )
        return hashlib.sha256(blob.encode()).hexdigest()

    def to_text(self) -> str:
        """What the recovery will do, for a person deciding whether to approve it."""
        lines = [
            f"RECOVERY after a halt of plan {self.from_digest[:12]}: {self.reason}",
            "The arm is holding where it stopped. If approved, it will:",
        ]
        for i, (x, y, z) in enumerate(self.waypoints, start=1):
            lines.append(
                f"  {i}. move the tool to ({x:.3f}, {y:.3f}, {z:.3f}) m at {self.speed} m/s"
            )
        if self.open_gripper:
            lines.append(
                f"  {len(self.waypoints) + 1}. open the gripper there (anything held drops)"
            )
        lines.append(
            f">>> AWAITING APPROVAL of this recovery (digest {self.digest[:12]}); nothing moves "
            "until then."
        )
        return "\n".join(lines)


def _waypoints(
    start: tuple[float, float, float], safe: tuple[float, float, float], clearance: float
) -> tuple[tuple[float, float, float], ...]:
    height = max(start[2] + clearance, safe[2])
    up = (start[0], start[1], height)
    over = (safe[0], safe[1], height)
    return (up, over)


def propose_recovery(
    start: Any,
    safe: Any,
    *,
    from_digest: str,
    reason: str,
    clearance: float = 0.05,
    speed: float = 0.1,
) -> RecoveryPlan:
    """The recovery from the tool at ``start`` to above ``safe`` (base frame, m).

    Raises:
        InvalidInputError: a position is not three finite numbers, or a number out of range.
    """
    try:
        s = tuple(float(v) for v in start)
        p = tuple(float(v) for v in safe)
        return RecoveryPlan(
            from_digest=from_digest,
            reason=reason,
            start=s,  # type: ignore[arg-type]
            safe=p,  # type: ignore[arg-type]
            clearance=clearance,
            speed=speed,
            waypoints=_waypoints(s, p, clearance),  # type: ignore[arg-type]
        )
    except (TypeError, ValueError, ValidationError) as exc:
        raise InvalidInputError(f"No recovery can be proposed from these values: {exc}") from None


@final
class ApprovedRecovery:
    """A sealed approval of one exact :class:`RecoveryPlan`; only :func:`approve_recovery`
    makes one. Final, uncopyable, holding nothing a caller can change."""

    __slots__ = ("__weakref__",)

    def __init_subclass__(cls, **kwargs: object) -> NoReturn:
        raise TypeError("ApprovedRecovery is final: it cannot be subclassed.")

    def __init__(self, *args: object, **kwargs: object) -> None:
        raise ApprovalError("An ApprovedRecovery can only be created by approve_recovery.")

    @property
    def recovery(self) -> RecoveryPlan:
        """A fresh copy of the approved recovery."""
        return RecoveryPlan.model_validate_json(_record(self)[0])

    @property
    def approver(self) -> str:
        """Who approved it."""
        return _record(self)[1]

    @property
    def used(self) -> bool:
        """Whether a run has taken this approval (:func:`take_recovery`); it runs once."""
        return _USES.used(_record(self)[2])

    def __setattr__(self, name: str, value: object) -> NoReturn:
        raise ApprovalError("An ApprovedRecovery cannot be modified.")

    def __reduce_ex__(self, protocol: object) -> NoReturn:
        raise ApprovalError("An ApprovedRecovery cannot be pickled or copied.")

    def __copy__(self) -> NoReturn:
        raise ApprovalError("An ApprovedRecovery cannot be copied.")

    def __deepcopy__(self, memo: object) -> NoReturn:
        raise ApprovalError("An ApprovedRecovery cannot be copied.")


_REGISTRY: weakref.WeakKeyDictionary[ApprovedRecovery, tuple[bytes, str, str, str]] = (
    weakref.WeakKeyDictionary()
)
_USES = Uses("recovery")


def _mac(blob: bytes, approver: str, serial: str) -> str:
    message = b"\x1f".join((blob, approver.encode(), serial.encode()))
    return hmac.new(_KEY, message, hashlib.sha256).hexdigest()


def _record(approved: object) -> tuple[bytes, str, str]:
    """The sealed recovery's JSON bytes, its approver and its serial (checked)."""
    rec = _REGISTRY.get(approved) if type(approved) is ApprovedRecovery else None
    if rec is None or not hmac.compare_digest(rec[3], _mac(rec[0], rec[1], rec[2])):
        raise ApprovalError("This recovery was not approved (forged or damaged); nothing moves.")
    return rec[0], rec[1], rec[2]


def require_recovery(approved: object) -> RecoveryPlan:
    """A fresh copy of an approved recovery, or ApprovalError."""
    if type(approved) is not ApprovedRecovery:
        raise ApprovalError(
            f"Recovery needs an ApprovedRecovery from approve_recovery, not "
            f"{type(approved).__name__}; nothing moves."
        )
    return approved.recovery


def take_recovery(approved: object) -> RecoveryPlan:
    """What a run of a recovery calls when it starts: the approved recovery, taken once.

    The check and the marking are one atomic step: of two runs of one approval, from one
    thread or several, exactly one gets the recovery.

    Raises:
        ApprovalError: ``approved`` is not an approved recovery, or a run already took it
            ("approve the recovery again"); nothing moves.
    """
    recovery = require_recovery(approved)
    _USES.take(_record(approved)[2])
    return recovery


def _ask(approve: Callable[[Any], object], own: RecoveryPlan) -> object:
    """The approver's answer about a copy of ``own``; ApprovalError naming it if it fails
    (its own ApprovalError stands; Ctrl-C passes through)."""
    try:
        return approve(RecoveryPlan.model_validate_json(own.model_dump_json()))
    except ApprovalError:
        raise
    except Exception as exc:
        raise approver_failed(exc, "Nothing will execute; the arm stays where it is.") from None


def approve_recovery(
    recovery: RecoveryPlan,
    approve: Callable[[Any], object],
    *,
    audit: AuditLog | None = None,
) -> ApprovedRecovery:
    """Ask ``approve`` (shown the recovery) and seal the recovery it approves.

    Raises:
        ApprovalError: ``recovery`` is not a valid RecoveryPlan (waypoints not derived from its
            start, safe place and clearance); the approver raised, or returned anything but a
            valid Decision (:func:`~.decision.valid_decision`: nothing is sealed); or the
            answer is not an approval.
    """
    if type(recovery) is not RecoveryPlan:
        raise ApprovalError(f"A recovery must be a RecoveryPlan, not {type(recovery).__name__}.")
    try:
        own = RecoveryPlan.model_validate_json(RecoveryPlan.model_dump_json(recovery))
    except ValidationError as exc:
        raise ApprovalError(f"This recovery is refused: {exc.errors()[0]['msg']}.") from None
    if audit is not None:
        audit.record("recovery_offered", digest=own.digest, recovery=own)
    try:
        decision = valid_decision(_ask(approve, own))
    except ApprovalError as exc:
        if audit is not None:
            audit.record(
                "recovery_decision",
                digest=own.digest,
                kind="invalid",
                approver=None,
                error=str(exc),
            )
        raise
    if audit is not None:
        audit.record(
            "recovery_decision",
            digest=own.digest,
            kind=decision.kind,
            approver=decision.approver,
            reason=decision.reason,
        )
    if decision.kind != "approve":
        raise ApprovalError(
            f"{decision.approver} did not approve the recovery ({decision.kind}); the arm stays "
            "where it is."
        )
    blob = own.model_dump_json().encode()
    serial = secrets.token_hex(8)
    approved = object.__new__(ApprovedRecovery)
    _REGISTRY[approved] = (blob, decision.approver, serial, _mac(blob, decision.approver, serial))
    _USES.forget_with(approved, serial)
    return approved
