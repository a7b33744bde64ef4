"""Decisions: a person's (or a policy's) answer to a plan, and what an approver is."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

from pydantic import BaseModel, ConfigDict, Field, model_validator

from hammr.plan import Plan

if TYPE_CHECKING:
    from hammr.grounded import GroundedPlan

__all__ = ["Approver", "Decision", "GroundedApprover"]


class Decision(BaseModel):
    """A person's (or a policy's) answer to a plan.

    Make one with :meth:`approve`, :meth:`reject` or :meth:`edit`.

    Attributes:
        kind: ``"approve"``, ``"reject"`` or ``"edit"``.
        approver: who decided (a person's name, or the policy's name).
        reason: why a plan was rejected (required for ``reject``).
        text: the edit request in words (required for ``edit``).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["approve", "reject", "edit"]
    approver: str = Field(min_length=1, max_length=200)
    reason: str | None = None
    text: str | None = None

    @model_validator(mode="after")
    def _check(self) -> Decision:
        if not self.approver.strip():
            raise ValueError("approver must name who decided")
        if self.kind == "reject" and not (self.reason and self.reason.strip()):
            raise ValueError("a rejection needs a reason")
        if self.kind == "edit" and not (self.text and self.text.strip()):
            raise ValueError("an edit decision needs the edit request as text")
        if self.kind != "edit" and self.text is not None:
            raise ValueError("only an edit decision carries text")
        if self.kind != "reject" and self.reason is not None:
            raise ValueError("only a rejection carries a reason")
        return self

    @classmethod
    def approve(cls, approver: str) -> Decision:
        """Approve the plan as shown."""
        return cls(kind="approve", approver=approver)

    @classmethod
    def reject(cls, reason: str, approver: str) -> Decision:
        """Reject the plan; nothing executes."""
        return cls(kind="reject", approver=approver, reason=reason)

    @classmethod
    def edit(cls, text: str, approver: str) -> Decision:
        """Ask for an edit in words ("lower the approach height by 2 cm")."""
        return cls(kind="edit", approver=approver, text=text)


Approver = Callable[[Plan], Decision]
"""Shows a plan to someone and returns their :class:`Decision`.

It may also have a ``notify(message: str)`` method, which the gate calls when a requested edit
was refused, and a ``review_grounded(plan, grounded)`` method (:class:`GroundedApprover`),
which the gate calls instead in the grounded order so that the person sees what the arm will do.
"""


@runtime_checkable
class GroundedApprover(Protocol):
    """An approver that can be shown the grounded plan (objects, tool goals, speeds, image)."""

    def __call__(self, plan: Plan) -> Decision: ...

    def review_grounded(self, plan: Plan, grounded: GroundedPlan) -> Decision:
        """Decide on ``plan`` as grounded in the scene."""
        ...
