"""Policies: approvers that decide without a person (for routine plans and benchmarks).

Every policy decides on the *derived* risk (:func:`hammr.approval.derive.derive`): a plan that
claims a lower risk than its task has is rejected, never believed.
"""

from __future__ import annotations

from hammr.approval.decision import MAX_REASON, Approver, Decision
from hammr.approval.derive import derive
from hammr.errors import ApprovalError, InvalidInputError
from hammr.plan import Plan, RiskLevel

__all__ = ["ALWAYS_APPROVE_NAME", "always_approve", "auto_approve"]

ALWAYS_APPROVE_NAME = "always_approve (benchmark: no human review)"
"""The approver name :func:`always_approve` writes into every decision and log record."""


class _AutoApprover:
    """See :func:`auto_approve`."""

    def __init__(self, max_risk: RiskLevel, person: Approver | None) -> None:
        self.max_risk = max_risk
        self.person = person
        self.name = f"auto_approve(max_risk={max_risk.name})"

    def __call__(self, plan: Plan) -> Decision:
        try:
            risk = derive(plan).risk
        except ApprovalError as exc:
            return Decision.reject(_reason(str(exc)), approver=self.name)
        if risk <= self.max_risk:
            return Decision.approve(approver=self.name)
        if self.person is not None:
            return self.person(plan)
        return Decision.reject(
            f"risk {risk.name} is above the automatic limit {self.max_risk.name} and no "
            "person approver was given",
            approver=self.name,
        )

    def notify(self, message: str) -> None:
        notify = getattr(self.person, "notify", None)
        if callable(notify):
            notify(message)


def _reason(text: str) -> str:
    """``text`` as a rejection's reason: one line, at most MAX_REASON characters (cut short
    with an ellipsis, never refused: a policy's rejection must stand)."""
    line = " ".join(text.split())
    return line if len(line) <= MAX_REASON else line[: MAX_REASON - 1] + "\u2026"


def auto_approve(
    max_risk: RiskLevel = RiskLevel.LOW, *, person: Approver | None = None
) -> Approver:
    """Approve plans up to ``max_risk`` automatically; ask ``person`` about the rest.

    Selective oversight for routine tasks: with the default, reach and push plans (LOW) run
    without a person, while grasping plans go to ``person`` (or are rejected if none is
    given). ``max_risk`` may be LOW or MEDIUM; HIGH-risk plans always need a person. The risk
    compared is the one the templates derive from the plan's task, never the plan's own claim.
    """
    if type(max_risk) is not RiskLevel:
        raise InvalidInputError("max_risk must be a RiskLevel (LOW or MEDIUM).")
    if max_risk is RiskLevel.HIGH:
        raise InvalidInputError(
            "auto_approve covers LOW or MEDIUM risk; HIGH-risk plans always need a person "
            "(benchmarks may use always_approve, which says so in the log)."
        )
    if person is not None and not callable(person):
        raise InvalidInputError("person must be an approver callable, or None.")
    return _AutoApprover(max_risk, person)


def always_approve(plan: Plan) -> Decision:
    """Approve every plan, for benchmarks: the approver name says so in every log record.

    The gate still derives the plan first, so a forged plan is refused before this is asked.
    """
    return Decision.approve(approver=ALWAYS_APPROVE_NAME)
