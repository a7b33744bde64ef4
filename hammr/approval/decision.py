"""Decisions: a person's (or a policy's) answer to a plan, and what an approver is."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hammr.errors import ApprovalError
from hammr.plan import Plan

if TYPE_CHECKING:
    from hammr.grounded import GroundedPlan

__all__ = [
    "MAX_APPROVER",
    "MAX_REASON",
    "MAX_TEXT",
    "Approver",
    "Decision",
    "GroundedApprover",
    "approver_failed",
    "valid_decision",
]

MAX_APPROVER = 200
"""Characters an approver's name may have at most."""
MAX_REASON = 2000
"""Characters a rejection's reason may have at most."""
MAX_TEXT = 2000
"""Characters an edit decision's request may have at most (the Planner reads at most
``hammr.language.MAX_COMMAND_LENGTH`` of them and says so)."""


class Decision(BaseModel):
    """A person's (or a policy's) answer to a plan.

    Make one with :meth:`approve`, :meth:`reject` or :meth:`edit`.

    Attributes:
        kind: ``"approve"``, ``"reject"`` or ``"edit"``.
        approver: who decided (a person's name, or the policy's name), one line of at most
            :data:`MAX_APPROVER` characters.
        reason: why a plan was rejected (required for ``reject``), one line of at most
            :data:`MAX_REASON` characters.
        text: the edit request in words (required for ``edit``), one line of at most
            :data:`MAX_TEXT` characters.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True)

    kind: Literal["approve", "reject", "edit"]
    approver: str = Field(min_length=1, max_length=MAX_APPROVER)
    reason: str | None = Field(default=None, max_length=MAX_REASON)
    text: str | None = Field(default=None, max_length=MAX_TEXT)

    @model_validator(mode="after")
    def _check(self) -> Decision:
        if not self.approver.strip():
            raise ValueError("approver must name who decided")
        for name in ("approver", "reason", "text"):
            value = getattr(self, name)
            if value is not None and not value.isprintable():
                raise ValueError(f"the {name} must be one line of text without control characters")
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


def valid_decision(answer: object) -> Decision:
    """A new Decision validated from every field of ``answer``, which must be exactly one.

    The gate and the recovery gate call this on whatever an approver returned: a Decision made
    with ``model_construct``, changed after it was made, of a subclass, or anything that only
    looks like one is refused, as is any field that ``Decision(...)`` would refuse.

    Raises:
        ApprovalError: ``answer`` is not a valid Decision; the message says why, beginning
            "The approver returned an invalid decision".
    """
    if type(answer) is not Decision:
        raise _invalid(
            f"{type(answer).__name__} is not a Decision (make one with Decision.approve, "
            "Decision.reject or Decision.edit)"
        )
    fields: dict[str, Any] = dict(object.__getattribute__(answer, "__dict__"))
    for name in Decision.model_fields:
        value = fields.get(name)
        if value is not None and type(value) is not str:
            raise _invalid(f"its {name} is {type(value).__name__}, not text")
    try:
        return Decision.model_validate(fields)
    except ValidationError as exc:
        error = exc.errors()[0] if exc.errors() else {"loc": (), "msg": "invalid"}
        where = ".".join(str(part) for part in error["loc"])
        raise _invalid(f"{where + ': ' if where else ''}{error['msg']}") from None


def approver_failed(exc: Exception, consequence: str = "Nothing will execute.") -> ApprovalError:
    """The one-line ApprovalError for an approver (or its ``notify``) that raised ``exc``."""
    if isinstance(exc, ValidationError) and exc.errors():
        error = exc.errors()[0]
        where = ".".join(str(part) for part in error["loc"])
        said = f"{where + ': ' if where else ''}{error['msg']}"
    else:
        said = " ".join(str(exc).split())
    return ApprovalError(
        f"The approver failed: {type(exc).__name__}{': ' + said if said else ''}. {consequence}"
    )


def _invalid(why: str) -> ApprovalError:
    return ApprovalError(
        f"The approver returned an invalid decision: {why}. Nothing will execute; the "
        "approver must return Decision.approve(name), Decision.reject(reason, name) or "
        "Decision.edit(text, name)."
    )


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
