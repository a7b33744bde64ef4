"""The approval gate: nothing moves without approval of exactly the plan that runs.

A caller supplies ``approve: Callable[[Plan], Decision]``. :func:`request_approval` shows it
the plan, loops through edit requests (each edit makes a new plan that needs its own
decision), and on approval returns an :class:`ApprovedPlan`: a seal of the plan's digest, the
approver and the time that only this module creates. Whatever executes takes the
ApprovedPlan and calls :func:`require_approval` (or :meth:`ApprovedPlan.verify`), which
re-checks the digest. A rejection raises :class:`~hammr.errors.ApprovalError`: nothing runs.

Built-in approvers: :class:`ConsoleApprover` (y / n / edit text), :func:`auto_approve` (routine
low-risk plans only, everything else to a person) and :func:`always_approve` (benchmarks; it
says so in the log).

Python cannot stop code that deliberately rewrites this module's internals; the seal guards
against everything short of that (constructing, copying, pickling or altering an approval,
altering the plan after approval, reusing an approval for another plan).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import hmac
import secrets
import sys
import weakref
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal, NoReturn, TextIO

from pydantic import BaseModel, ConfigDict, Field, model_validator

from hammr.errors import ApprovalError, EditError, InvalidInputError
from hammr.plan import Plan, RiskLevel

if TYPE_CHECKING:
    from hammr.audit import AuditLog
    from hammr.planner import Planner

__all__ = [
    "ALWAYS_APPROVE_NAME",
    "ApprovedPlan",
    "Approver",
    "ConsoleApprover",
    "Decision",
    "always_approve",
    "auto_approve",
    "request_approval",
    "require_approval",
]

ALWAYS_APPROVE_NAME = "always_approve (benchmark: no human review)"
"""The approver name :func:`always_approve` writes into every decision and log record."""

_MAX_ROUNDS = 20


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
"""Shows a plan to someone and returns their :class:`Decision`. It may also have a
``notify(message: str)`` method, which the gate calls when a requested edit was refused."""


# ==================================================================== the seal
_SECRET = secrets.token_bytes(32)
_GATE = object()
_ISSUED: weakref.WeakSet[ApprovedPlan] = weakref.WeakSet()


def _seal(digest: str, approver: str, approved_at: _dt.datetime, serial: str) -> str:
    message = f"{digest}|{approver}|{approved_at.isoformat()}|{serial}".encode()
    return hmac.new(_SECRET, message, hashlib.sha256).hexdigest()


class ApprovedPlan:
    """A sealed approval of one exact plan. Only :func:`request_approval` creates one.

    Attributes (read-only): ``plan`` (the approved plan), ``digest`` (its SHA-256),
    ``approver``, ``approved_at`` (UTC). Constructing, copying, pickling or modifying an
    ApprovedPlan raises :class:`~hammr.errors.ApprovalError`.
    """

    __slots__ = ("__weakref__", "_approved_at", "_approver", "_digest", "_plan", "_seal", "_serial")

    _plan: Plan
    _digest: str
    _approver: str
    _approved_at: _dt.datetime
    _serial: str
    _seal: str

    def __init__(self, *args: object, **kwargs: object) -> None:
        raise ApprovalError(
            "An ApprovedPlan can only be created by hammr.approval.request_approval after a "
            "decision to approve."
        )

    @classmethod
    def _issue(cls, key: object, plan: Plan, approver: str) -> ApprovedPlan:
        if key is not _GATE:
            raise ApprovalError("An ApprovedPlan can only be created by request_approval.")
        own = Plan.model_validate_json(plan.model_dump_json())  # an independent copy
        approved = object.__new__(cls)
        at = _dt.datetime.now(_dt.timezone.utc)
        serial = secrets.token_hex(8)
        for name, value in (
            ("_plan", own),
            ("_digest", own.digest),
            ("_approver", approver),
            ("_approved_at", at),
            ("_serial", serial),
            ("_seal", _seal(own.digest, approver, at, serial)),
        ):
            object.__setattr__(approved, name, value)
        _ISSUED.add(approved)
        return approved

    # ------------------------------------------------------------- read-only
    @property
    def plan(self) -> Plan:
        """The approved plan (checked against the seal on every access)."""
        self._check_seal()
        return self._plan

    @property
    def digest(self) -> str:
        """SHA-256 hex of the approved plan's content."""
        return self._digest

    @property
    def approver(self) -> str:
        """Who approved."""
        return self._approver

    @property
    def approved_at(self) -> _dt.datetime:
        """When, UTC."""
        return self._approved_at

    def verify(self, plan: Plan | None = None) -> Plan:
        """Re-check the seal, and that ``plan`` (if given) is exactly the approved plan.

        Returns:
            The approved plan.

        Raises:
            ApprovalError: the approval is forged or damaged, the approved plan was altered,
                or ``plan`` differs from it (e.g. an edited version).
        """
        self._check_seal()
        if plan is not None:
            if not isinstance(plan, Plan):
                raise ApprovalError(f"Expected the approved Plan, not {type(plan).__name__}.")
            actual = plan.compute_digest()
            if actual != self._digest or plan.digest != self._digest:
                raise ApprovalError(
                    f"This plan (version {plan.version}, digest {actual[:12]}) is not the approved "
                    f"one (digest {self._digest[:12]}); an edited or altered plan needs a new "
                    "approval. Nothing will execute."
                )
        return self._plan

    def _check_seal(self) -> None:
        try:
            issued = self in _ISSUED
            digest, approver, at, serial, seal, plan = (
                self._digest,
                self._approver,
                self._approved_at,
                self._serial,
                self._seal,
                self._plan,
            )
        except AttributeError:
            issued = False
        if not issued or not hmac.compare_digest(seal, _seal(digest, approver, at, serial)):
            raise ApprovalError(
                "This ApprovedPlan was not issued by request_approval (forged or damaged). "
                "Nothing will execute."
            )
        if plan.compute_digest() != digest:
            raise ApprovalError(
                "The approved plan was altered after approval; its content no longer matches "
                "the sealed digest. Nothing will execute."
            )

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
        return (
            f"ApprovedPlan(task={self._plan.task!r}, version={self._plan.version}, "
            f"digest={self._digest[:12]!r}, approver={self._approver!r}, "
            f"approved_at={self._approved_at.isoformat()!r})"
        )


def require_approval(approved: object, plan: Plan | None = None) -> Plan:
    """What an executor calls first: the approved plan, or :class:`ApprovalError`.

    Args:
        approved: must be an :class:`ApprovedPlan` from :func:`request_approval`.
        plan: if given, must be exactly the approved plan.
    """
    if not isinstance(approved, ApprovedPlan):
        raise ApprovalError(
            f"Execution needs an ApprovedPlan from hammr.approval.request_approval, not "
            f"{type(approved).__name__}. Approve the plan first; nothing will execute."
        )
    return approved.verify(plan)


# ===================================================================== the gate
def request_approval(
    plan: Plan,
    approve: Approver,
    *,
    planner: Planner | None = None,
    audit: AuditLog | None = None,
    max_rounds: int = _MAX_ROUNDS,
) -> ApprovedPlan:
    """Ask ``approve`` about ``plan`` until it approves or rejects.

    Each edit request goes to ``planner.edit``; the edited plan (new digest) is shown again
    and needs its own decision. A refused edit is reported to the approver's ``notify``
    method (if any) and the same plan is shown again. Every plan shown, edit and decision is
    recorded in ``audit`` when given.

    Returns:
        The ApprovedPlan of the plan finally approved (which may be an edited version).

    Raises:
        ApprovalError: the plan was rejected, the approver returned something other than a
            Decision, an edit was asked without a ``planner``, the plan changed while it was
            shown, or ``max_rounds`` decisions passed without approval or rejection.
            Nothing may execute.
    """
    if not isinstance(plan, Plan):
        raise ApprovalError(f"request_approval needs a Plan, not {type(plan).__name__}.")
    if not callable(approve):
        raise InvalidInputError("approve must be a callable taking a Plan, returning a Decision.")
    if isinstance(max_rounds, bool) or not isinstance(max_rounds, int) or max_rounds < 1:
        raise InvalidInputError("max_rounds must be a positive integer.")
    current = plan
    for _ in range(max_rounds):
        digest = current.compute_digest()
        if digest != current.digest:
            raise ApprovalError("The plan was altered after it was made; make it again.")
        _log(audit, "plan", digest=digest, version=current.version, plan=current)
        decision = approve(current)
        if not isinstance(decision, Decision):
            _log(audit, "decision", digest=digest, kind="invalid", approver=None)
            raise ApprovalError(
                f"The approver returned {type(decision).__name__}, not a Decision; nothing "
                "will execute."
            )
        if current.compute_digest() != digest:
            raise ApprovalError("The plan was altered while it was being reviewed.")
        _log(
            audit,
            "decision",
            digest=digest,
            version=current.version,
            kind=decision.kind,
            approver=decision.approver,
            reason=decision.reason,
            text=decision.text,
        )
        if decision.kind == "approve":
            return ApprovedPlan._issue(_GATE, current, decision.approver)
        if decision.kind == "reject":
            raise ApprovalError(
                f"{decision.approver} rejected the plan: {decision.reason}. Nothing will execute."
            )
        if planner is None:
            raise ApprovalError(
                "An edit was requested, but request_approval was given no planner= to apply "
                "it. Nothing will execute."
            )
        assert decision.text is not None
        try:
            edited = planner.edit(current, decision.text)
        except EditError as exc:
            _log(audit, "edit_refused", digest=digest, text=decision.text, error=str(exc))
            _notify(approve, f"Edit not applied: {exc}")
            continue
        _log(
            audit,
            "edit",
            from_digest=digest,
            to_digest=edited.digest,
            version=edited.version,
            text=decision.text,
            changes=list(edited.history[-1].changes),
            approver=decision.approver,
        )
        current = edited
    raise ApprovalError(
        f"No approval or rejection after {max_rounds} rounds; nothing will execute."
    )


def _log(audit: AuditLog | None, event: str, **data: Any) -> None:
    if audit is not None:
        audit.record(event, **data)


def _notify(approve: object, message: str) -> None:
    notify = getattr(approve, "notify", None)
    if callable(notify):
        notify(message)


# ================================================================ built-ins
class ConsoleApprover:
    """Shows the plan on a text stream and reads y / n / an edit request.

    Args:
        name: who is approving (recorded as the approver).
        input, output: streams; default ``sys.stdin`` / ``sys.stdout`` at call time.

    Answers: ``y`` / ``yes`` approves; ``n`` / ``no`` rejects (a reason is then asked;
    ``n: reason`` gives it at once); anything else is an edit request. End of input rejects.
    """

    def __init__(
        self,
        name: str = "console user",
        *,
        input: TextIO | None = None,
        output: TextIO | None = None,
    ) -> None:
        if not isinstance(name, str) or not name.strip():
            raise InvalidInputError("name must say who approves at this console.")
        self.name = name.strip()
        self._input = input
        self._output = output

    def _io(self) -> tuple[TextIO, TextIO]:
        return (self._input or sys.stdin, self._output or sys.stdout)

    def __call__(self, plan: Plan) -> Decision:
        reader, writer = self._io()
        writer.write(plan.to_text() + "\n")
        while True:
            writer.write(
                "Approve this plan? [y]es / [n]o / or type an edit "
                "(e.g. 'lower the approach height by 2 cm'): "
            )
            writer.flush()
            line = reader.readline()
            if not line:
                writer.write("\n")
                return Decision.reject("input ended before a decision", approver=self.name)
            answer = line.strip()
            lowered = answer.lower()
            if not answer:
                continue
            if lowered in {"y", "yes", "approve"}:
                return Decision.approve(approver=self.name)
            if lowered in {"n", "no", "reject"}:
                writer.write("Reason for rejecting (optional): ")
                writer.flush()
                reason = reader.readline().strip()
                return Decision.reject(reason or "rejected at the console", approver=self.name)
            for prefix in ("n:", "no:", "reject:"):
                if lowered.startswith(prefix):
                    reason = answer[len(prefix) :].strip() or "rejected at the console"
                    return Decision.reject(reason, approver=self.name)
            return Decision.edit(answer, approver=self.name)

    def notify(self, message: str) -> None:
        """Show a message from the gate (e.g. why an edit was refused)."""
        self._io()[1].write(message + "\n")


class _AutoApprover:
    """See :func:`auto_approve`."""

    def __init__(self, max_risk: RiskLevel, person: Approver | None) -> None:
        self.max_risk = max_risk
        self.person = person
        self.name = f"auto_approve(max_risk={max_risk.name})"

    def __call__(self, plan: Plan) -> Decision:
        if plan.risk <= self.max_risk:
            return Decision.approve(approver=self.name)
        if self.person is not None:
            return self.person(plan)
        return Decision.reject(
            f"risk {plan.risk.name} is above the automatic limit {self.max_risk.name} and no "
            "person approver was given",
            approver=self.name,
        )

    def notify(self, message: str) -> None:
        _notify(self.person, message)


def auto_approve(
    max_risk: RiskLevel = RiskLevel.LOW, *, person: Approver | None = None
) -> Approver:
    """Approve plans up to ``max_risk`` automatically; ask ``person`` about the rest.

    Selective oversight for routine tasks: with the default, reach and push plans (LOW) run
    without a person, while grasping plans go to ``person`` (or are rejected if none is
    given). ``max_risk`` may be LOW or MEDIUM; HIGH-risk plans always need a person.
    """
    if not isinstance(max_risk, RiskLevel):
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
    """Approve every plan, for benchmarks: the approver name says so in every log record."""
    return Decision.approve(approver=ALWAYS_APPROVE_NAME)
