"""The seal: an approval of one exact plan (and its grounding) that only the gate creates.

An :class:`ApprovedPlan` holds nothing a caller can reach: what was approved lives in this
module's private registry as plain immutable data (the canonical JSON bytes of the plan and of
the grounded plan, their digests, the approver, the time), bound together by an HMAC under a
key made when hammr is imported. Every read hands out a fresh copy. The executor takes a
:class:`SealedPlan` snapshot of those bytes and calls :meth:`SealedPlan.check` before each step.
Taking the snapshot uses the approval up (:mod:`.once`): an approval runs exactly once,
whoever presents it, and a second snapshot of it is refused.

What an in-process seal can stop, and what it cannot, is said in docs/approval.md: it stops
mistakes and careless code (a forged or subclassed approval, a plan changed after approval,
an approval reused for another plan, a callback changing what runs), not hostile code running in
the same process, which can call private names and do anything. The boundary against that is a
separate process that holds the robot (the MCP server).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import hmac
import secrets
import weakref
from dataclasses import dataclass
from typing import NoReturn, final

from hammr.approval.once import Uses
from hammr.errors import ApprovalError
from hammr.grounded import GroundedPlan
from hammr.plan import Plan

__all__ = ["ApprovedPlan", "SealedPlan", "require_approval"]

_KEY = secrets.token_bytes(32)


@dataclass(frozen=True, slots=True)
class _Record:
    plan_json: bytes
    digest: str
    grounded_json: bytes | None
    grounded_digest: str | None
    approver: str
    approved_at: str
    serial: str
    mac: str


def _mac(
    plan_json: bytes,
    digest: str,
    grounded_json: bytes | None,
    grounded_digest: str | None,
    approver: str,
    approved_at: str,
    serial: str,
) -> str:
    parts = (
        hashlib.sha256(plan_json).hexdigest(),
        digest,
        hashlib.sha256(grounded_json or b"").hexdigest(),
        grounded_digest or "",
        approver,
        approved_at,
        serial,
    )
    return hmac.new(_KEY, "\x1f".join(parts).encode(), hashlib.sha256).hexdigest()


def _intact(rec: object) -> bool:
    if type(rec) is not _Record:
        return False
    expected = _mac(
        rec.plan_json,
        rec.digest,
        rec.grounded_json,
        rec.grounded_digest,
        rec.approver,
        rec.approved_at,
        rec.serial,
    )
    return hmac.compare_digest(rec.mac, expected)


_REGISTRY: weakref.WeakKeyDictionary[ApprovedPlan, _Record] = weakref.WeakKeyDictionary()
_USES = Uses("plan")


@final
class ApprovedPlan:
    """A sealed approval of one exact plan (and the grounded plan shown, when there was one).

    Only :func:`hammr.approval.request_approval` creates one. It cannot be constructed,
    subclassed (``TypeError``), copied, pickled or modified (:class:`ApprovalError`).

    Attributes (read-only; every read returns a fresh copy): ``plan``, ``digest``,
    ``grounded`` (or ``None``), ``grounded_digest``, ``approver``, ``approved_at`` (UTC),
    ``used`` (whether an execution has taken it: an approval runs exactly once).
    """

    __slots__ = ("__weakref__",)

    def __init_subclass__(cls, **kwargs: object) -> NoReturn:
        raise TypeError("ApprovedPlan is final: it cannot be subclassed.")

    def __init__(self, *args: object, **kwargs: object) -> None:
        raise ApprovalError(
            "An ApprovedPlan can only be created by hammr.approval.request_approval after a "
            "decision to approve."
        )

    # ------------------------------------------------------------- read-only
    @property
    def plan(self) -> Plan:
        """A fresh copy of the approved plan."""
        return Plan.model_validate_json(_record(self).plan_json)

    @property
    def digest(self) -> str:
        """SHA-256 hex of the approved plan's content."""
        return _record(self).digest

    @property
    def grounded(self) -> GroundedPlan | None:
        """A fresh copy of the grounded plan that was shown and sealed, or ``None``."""
        blob = _record(self).grounded_json
        return None if blob is None else GroundedPlan.model_validate_json(blob)

    @property
    def grounded_digest(self) -> str | None:
        """Digest of the sealed grounded plan, or ``None`` when none was shown."""
        return _record(self).grounded_digest

    @property
    def approver(self) -> str:
        """Who approved."""
        return _record(self).approver

    @property
    def approved_at(self) -> _dt.datetime:
        """When, UTC."""
        return _dt.datetime.fromisoformat(_record(self).approved_at)

    def verify(self, plan: Plan | None = None) -> Plan:
        """Re-check the seal, and that ``plan`` (if given) is exactly the approved plan.

        Returns:
            A fresh copy of the approved plan.

        Raises:
            ApprovalError: the approval is forged or damaged, or ``plan`` differs from the
                approved one (e.g. an edited version).
        """
        rec = _record(self)
        if plan is not None:
            if type(plan) is not Plan:
                raise ApprovalError(f"Expected the approved Plan, not {type(plan).__name__}.")
            try:
                actual = Plan.model_validate_json(Plan.model_dump_json(plan)).digest
            except ValueError:
                actual = "(not a valid plan)"
            if actual != rec.digest:
                raise ApprovalError(
                    f"This plan (digest {actual[:12]}) is not the approved one (digest "
                    f"{rec.digest[:12]}); an edited or altered plan needs a new approval. "
                    "Nothing will execute."
                )
        return Plan.model_validate_json(rec.plan_json)

    @property
    def used(self) -> bool:
        """Whether an execution has taken this approval (:meth:`snapshot`); it runs once."""
        return _USES.used(_record(self).serial)

    def snapshot(self) -> SealedPlan:
        """The executor's private copy: the sealed bytes, checked, as plain immutable data.

        Taking it uses the approval: the first snapshot is the one execution it allows, and
        the check and the marking are one atomic step (two executors at once: one proceeds).

        Raises:
            ApprovalError: the approval is forged or damaged, or was already used by an
                execution ("approve the plan again"); nothing may move.
        """
        rec = _record(self)
        _USES.take(rec.serial)
        return SealedPlan(rec.plan_json, rec.digest, rec.grounded_json, rec.grounded_digest, rec)

    # --------------------------------------------------------------- guards
    def __setattr__(self, name: str, value: object) -> NoReturn:
        raise ApprovalError("An ApprovedPlan cannot be modified.")

    def __delattr__(self, name: str) -> NoReturn:
        raise ApprovalError("An ApprovedPlan cannot be modified.")

    def __copy__(self) -> NoReturn:
        raise ApprovalError("An ApprovedPlan cannot be copied; pass the original.")

    def __deepcopy__(self, memo: object) -> NoReturn:
        raise ApprovalError("An ApprovedPlan cannot be copied; pass the original.")

    def __reduce_ex__(self, protocol: object) -> NoReturn:
        raise ApprovalError("An ApprovedPlan cannot be pickled or copied.")

    def __repr__(self) -> str:
        rec = _REGISTRY.get(self)
        if rec is None:
            return "ApprovedPlan(<not issued>)"
        return (
            f"ApprovedPlan(digest={rec.digest[:12]!r}, approver={rec.approver!r}, "
            f"approved_at={rec.approved_at!r})"
        )


@final
@dataclass(frozen=True, slots=True, eq=False)
class SealedPlan:
    """What the executor runs from: the sealed bytes of the plan and its grounding.

    Plain immutable data, taken from the seal's registry, never from an object a caller holds.
    :meth:`check` re-verifies it against the seal (call it before every step).
    """

    def __init_subclass__(cls, **kwargs: object) -> NoReturn:
        raise TypeError("SealedPlan is final: it cannot be subclassed.")

    plan_json: bytes
    digest: str
    grounded_json: bytes | None
    grounded_digest: str | None
    _record: _Record

    def check(self) -> None:
        """Raise ApprovalError unless this snapshot is exactly what was sealed."""
        rec = self._record
        same = (
            type(self) is SealedPlan
            and _intact(rec)
            and type(self.plan_json) is bytes
            and self.plan_json == rec.plan_json
            and self.digest == rec.digest
            and self.grounded_json == rec.grounded_json
            and self.grounded_digest == rec.grounded_digest
        )
        if not same:
            raise ApprovalError(
                "The plan being executed no longer matches its approval; the arm stops here."
            )

    def plan(self) -> Plan:
        """A fresh Plan parsed from the sealed bytes (checked against the sealed digest)."""
        self.check()
        plan = Plan.model_validate_json(self.plan_json)
        if plan.digest != self.digest:  # pragma: no cover - the bytes were sealed with it
            raise ApprovalError("The sealed plan does not match its digest.")
        return plan

    def grounded(self) -> GroundedPlan | None:
        """A fresh GroundedPlan parsed from the sealed bytes, or ``None``."""
        self.check()
        if self.grounded_json is None:
            return None
        return GroundedPlan.model_validate_json(self.grounded_json)


def _record(approved: object) -> _Record:
    rec = _REGISTRY.get(approved) if type(approved) is ApprovedPlan else None
    if rec is None or not _intact(rec):
        raise ApprovalError(
            "This ApprovedPlan was not issued by request_approval (forged or damaged). "
            "Nothing will execute."
        )
    return rec


def _issue(plan: Plan, grounded: GroundedPlan | None, approver: str) -> ApprovedPlan:
    """Seal ``plan`` (and ``grounded``); called by the gate only, on its own derived copies."""
    plan_json = Plan.model_dump_json(plan).encode("utf-8")
    digest = Plan.model_validate_json(plan_json).digest
    grounded_json: bytes | None = None
    grounded_digest: str | None = None
    if grounded is not None:
        grounded_json = GroundedPlan.model_dump_json(grounded).encode("utf-8")
        grounded_digest = GroundedPlan.model_validate_json(grounded_json).digest
    at = _dt.datetime.now(_dt.timezone.utc).isoformat()
    serial = secrets.token_hex(8)
    mac = _mac(plan_json, digest, grounded_json, grounded_digest, approver, at, serial)
    approved = object.__new__(ApprovedPlan)
    _REGISTRY[approved] = _Record(
        plan_json, digest, grounded_json, grounded_digest, approver, at, serial, mac
    )
    _USES.forget_with(approved, serial)
    return approved


def require_approval(approved: object, plan: Plan | None = None) -> Plan:
    """What an executor calls first: a fresh copy of the approved plan, or ApprovalError.

    Args:
        approved: must be an :class:`ApprovedPlan` from :func:`request_approval` (checked by
            exact type: neither a subclass nor an object claiming the class passes).
        plan: if given, must be exactly the approved plan.
    """
    if type(approved) is not ApprovedPlan:
        raise ApprovalError(
            f"Execution needs an ApprovedPlan from hammr.approval.request_approval, not "
            f"{type(approved).__name__}. Approve the plan first; nothing will execute."
        )
    return approved.verify(plan)
