"""PlanBook: the plans an operator core knows, by digest, and what became of each.

Plans are made here from words (a command, an edit request) by the server's own planner,
never accepted as data from a client, so every plan in the book is what its spec builds.

A plan's status moves one way per proposal: ``awaiting_approval`` -> ``approved`` (or
``rejected``) -> ``executing`` -> ``executed`` (or back to ``awaiting_approval`` when the
execution ended before motion: its approval is used all the same). Every move is a
compare-and-set (:meth:`PlanBook.transition`): it happens only from the status the caller
expects, under the book's lock, so of two requests racing for one move exactly one wins and the
other gets a :class:`PlanStateError`.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace
from typing import Literal

from hammr.errors import ApprovalError, InvalidInputError
from hammr.plan import Plan

__all__ = ["PlanBook", "PlanRecord", "PlanStateError", "PlanStatus", "refusal"]

PlanStatus = Literal["awaiting_approval", "approved", "rejected", "executing", "executed"]


class PlanStateError(ApprovalError):
    """The plan is past the step a request asks for: already approved, executing or executed
    (a plan is decided once, and its approval is used by one execution). Nothing changed and
    nothing started."""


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

    def expect(self, digest: object, statuses: tuple[PlanStatus, ...], doing: str) -> PlanRecord:
        """The record of ``digest`` when its status is one of ``statuses``.

        Args:
            digest: the plan's digest.
            statuses: the statuses ``doing`` may start from.
            doing: what the caller means to do, in words ("approve", "reject", "execute").

        Raises:
            InvalidInputError: no plan has that digest.
            PlanStateError: the plan is already approved, executing or executed.
            ApprovalError: the plan was rejected, or awaits a decision ``doing`` needs.
        """
        record = self.get(digest)
        if record.status not in statuses:
            raise refusal(record, doing)
        return record

    def transition(
        self,
        digest: str,
        status: PlanStatus,
        *,
        expect: tuple[PlanStatus, ...],
        approver: str | None,
        reason: str | None,
        doing: str,
    ) -> PlanRecord:
        """Move plan ``digest`` to ``status``, only from one of ``expect`` (one atomic step).

        Returns the new record. Raises like :meth:`expect` (and changes nothing) when the plan
        is in another status now.
        """
        with self._lock:
            old = self._records.get(digest)
            if old is None:
                raise InvalidInputError(f"No plan has the digest {digest!r}.")
            if old.status not in expect:
                raise refusal(old, doing)
            record = replace(old, status=status, approver=approver, reason=reason)
            self._records[digest] = record
            return record

    def set(
        self, digest: str, status: PlanStatus, *, approver: str | None, reason: str | None
    ) -> PlanRecord:
        """Record what became of plan ``digest``, whatever its status was; returns the new
        record. (The operator core moves plans with :meth:`transition` only.)"""
        with self._lock:
            old = self._records[digest]
            record = replace(old, status=status, approver=approver, reason=reason)
            self._records[digest] = record
            return record

    def records(self) -> tuple[PlanRecord, ...]:
        """Every record, oldest first."""
        with self._lock:
            return tuple(self._records.values())


def refusal(record: PlanRecord, doing: str) -> ApprovalError:
    """Why ``doing`` (in words: "approve", "reject", "execute") is refused for ``record`` in
    its status now: a :class:`PlanStateError` for a plan already approved, executing or
    executed; an :class:`~hammr.errors.ApprovalError` for a rejected plan or one that awaits
    the operator's decision."""
    short = record.plan.digest[:12]
    if record.status == "approved":
        return PlanStateError(
            f"Plan {short} was already approved by {record.approver}; a plan is decided once "
            "and its approval is used by one execution, so the request to "
            f"{doing} it changed nothing."
        )
    if record.status == "executing":
        by = "" if record.approver is None else f" with {record.approver}'s approval"
        return PlanStateError(
            f"Plan {short} is executing now{by}; an approval is used once. Stop the arm to cut "
            "it short. Nothing else started."
        )
    if record.status == "executed":
        return PlanStateError(
            f"Plan {short} was already executed with its approval; an approval is used once. "
            "Propose it again for a new decision. Nothing moved."
        )
    if record.status == "rejected":
        return ApprovalError(
            f"The operator ({record.approver}) rejected plan {short}: {record.reason}. "
            "Propose it again for a new decision. Nothing moved."
        )
    return ApprovalError(
        f"Plan {short} (version {record.plan.version}) is awaiting the operator's approval at "
        "the server; no tool call can approve it. Ask the operator, then call execute_plan "
        "again. Nothing moved."
    )
