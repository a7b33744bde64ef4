"""PlanBook: the plans an operator core knows, by digest, and what became of each.

Plans are made here from words (a command, an edit request) by the server's own planner,
never accepted as data from a client, so every plan in the book is what its spec builds.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace
from typing import Literal

from hammr.errors import InvalidInputError
from hammr.plan import Plan

__all__ = ["PlanBook", "PlanRecord", "PlanStatus"]

PlanStatus = Literal["awaiting_approval", "approved", "rejected", "executing", "executed"]


@dataclass(frozen=True, eq=False)
class PlanRecord:
    """One plan and its fate.

    Attributes:
        plan: the plan.
        status: ``awaiting_approval`` (the operator has not decided), ``approved`` (an
            unused operator approval exists), ``rejected``, ``executing`` or ``executed``.
        proposed_by: the controller that proposed or edited it into being.
        parent: the digest of the plan it was edited from, ``None`` for a new plan.
        approver: who approved or rejected it, ``None`` while undecided.
        reason: why it was rejected, ``None`` otherwise.
    """

    plan: Plan
    status: PlanStatus
    proposed_by: str
    parent: str | None = None
    approver: str | None = None
    reason: str | None = None

    def to_dict(self) -> dict[str, object]:
        """Plain data for tool results, pages and logs."""
        return {
            "digest": self.plan.digest,
            "version": self.plan.version,
            "task": self.plan.task,
            "status": self.status,
            "proposed_by": self.proposed_by,
            "parent": self.parent,
            "approver": self.approver,
            "reason": self.reason,
        }


class PlanBook:
    """Plans by digest (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._records: dict[str, PlanRecord] = {}

    def add(self, plan: Plan, proposed_by: str, parent: str | None = None) -> PlanRecord:
        """Keep ``plan``. A plan already known keeps its record, except that one executed or
        rejected before awaits a new decision again (proposing it again asks anew)."""
        with self._lock:
            known = self._records.get(plan.digest)
            if known is not None and known.status in ("executed", "rejected"):
                known = replace(known, status="awaiting_approval", approver=None, reason=None)
                self._records[plan.digest] = known
            if known is not None:
                return known
            record = PlanRecord(plan, "awaiting_approval", proposed_by, parent)
            self._records[plan.digest] = record
            return record

    def get(self, digest: object) -> PlanRecord:
        """The record of ``digest``.

        Raises:
            InvalidInputError: no plan has that digest (or it is not a digest).
        """
        if not isinstance(digest, str) or not digest.strip():
            raise InvalidInputError("digest must be the 64-character digest of a proposed plan.")
        with self._lock:
            record = self._records.get(digest.strip().lower())
        if record is None:
            raise InvalidInputError(
                f"No plan has the digest {digest!r}; propose_plan returns the digest to use."
            )
        return record

    def set(
        self, digest: str, status: PlanStatus, *, approver: str | None, reason: str | None
    ) -> PlanRecord:
        """Record what became of plan ``digest``; returns the new record."""
        with self._lock:
            old = self._records[digest]
            record = replace(old, status=status, approver=approver, reason=reason)
            self._records[digest] = record
            return record

    def records(self) -> tuple[PlanRecord, ...]:
        """Every record, oldest first."""
        with self._lock:
            return tuple(self._records.values())
