"""The gate loop: show a derived plan, apply edits, and seal what is approved.

:func:`request_approval` derives every plan before anyone sees it (:mod:`.derive`), shows the
approver a copy (with its grounding in the grounded order), loops through edit requests (each
edit makes a new plan that needs its own decision), and on approval seals its own derived copy
(:mod:`.seal`). A rejection raises :class:`~hammr.errors.ApprovalError`: nothing runs.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from hammr.approval.decision import Approver, approver_failed, valid_decision
from hammr.approval.derive import derive
from hammr.approval.seal import ApprovedPlan, _issue
from hammr.errors import ApprovalError, EditError, InvalidInputError, PlanningError
from hammr.grounded import GroundedPlan
from hammr.plan import Plan

if TYPE_CHECKING:
    from hammr.audit import AuditLog
    from hammr.planner import Planner

__all__ = ["MAX_ROUNDS", "Grounder", "request_approval"]

MAX_ROUNDS = 20
"""Decisions asked for at most before the gate gives up (nothing executes)."""

Grounder = Callable[[Plan], GroundedPlan]
"""Binds a plan to the perceived scene (see :meth:`hammr.agents.MotionAgent.ground`)."""


def request_approval(
    plan: Plan,
    approve: Approver,
    *,
    planner: Planner | None = None,
    audit: AuditLog | None = None,
    max_rounds: int = MAX_ROUNDS,
    ground: Grounder | None = None,
) -> ApprovedPlan:
    """Ask ``approve`` about ``plan`` until it approves or rejects.

    Every plan is first derived from its spec and recorded edits; one the templates do not
    rebuild exactly is refused before the approver is asked. With ``ground``, each plan shown is
    grounded in the scene first and the approver's ``review_grounded(plan, grounded)`` is called
    when it has one; the seal then covers the grounded plan too. Each edit request goes to
    ``planner.edit``; the edited plan (new digest) is derived and shown again and needs its own
    decision. A refused edit is reported to the approver's ``notify`` method (if any) and the
    same plan is shown again. Every plan shown, edit and decision is recorded in ``audit``.

    Returns:
        The ApprovedPlan of the plan finally approved (which may be an edited version).

    Raises:
        ApprovalError: the plan is not what its spec builds, it was rejected, the approver
            returned anything but a valid Decision (:func:`~.decision.valid_decision`) or
            raised (the message names its exception), the planner failed on an edit
            request other than by refusing it, an edit was asked without a
            ``planner``, the grounding does not match the plan, or ``max_rounds`` decisions
            passed without approval or rejection. Nothing may execute.
        InvalidInputError: ``approve``, ``planner``, ``ground`` or ``max_rounds`` is malformed.
    """
    if not callable(approve):
        raise InvalidInputError("approve must be a callable taking a Plan, returning a Decision.")
    if isinstance(max_rounds, bool) or not isinstance(max_rounds, int) or max_rounds < 1:
        raise InvalidInputError("max_rounds must be a positive integer.")
    if ground is not None and not callable(ground):
        raise InvalidInputError("ground must be a callable taking a Plan, returning a grounding.")
    if planner is not None and not callable(getattr(planner, "edit", None)):
        raise InvalidInputError("planner must be a hammr Planner (it has no edit method).")
    current = _derive(plan, audit)
    for _ in range(max_rounds):
        grounded = _ground(ground, current)
        _log(
            audit,
            "plan",
            digest=current.digest,
            version=current.version,
            plan=current,
            grounded=None if grounded is None else _grounded_record(grounded),
        )
        try:
            decision = valid_decision(_ask(approve, current, grounded))
        except ApprovalError as exc:
            _log(
                audit,
                "decision",
                digest=current.digest,
                version=current.version,
                kind="invalid",
                approver=None,
                error=str(exc),
            )
            raise
        _log(
            audit,
            "decision",
            digest=current.digest,
            grounded_digest=None if grounded is None else grounded.digest,
            version=current.version,
            kind=decision.kind,
            approver=decision.approver,
            reason=decision.reason,
            text=decision.text,
        )
        if decision.kind == "approve":
            return _issue(current, grounded, decision.approver)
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
            edited = planner.edit(_shown(current), decision.text)
        except (EditError, InvalidInputError, PlanningError, ValidationError) as exc:
            message = str(exc) if not isinstance(exc, ValidationError) else _pydantic(exc)
            _log(audit, "edit_refused", digest=current.digest, text=decision.text, error=message)
            _notify(approve, f"Edit not applied: {message}")
            continue
        except ApprovalError:
            raise
        except Exception as exc:  # the planner's own fault (e.g. its interpreter): one line
            said = " ".join(str(exc).split())
            raise ApprovalError(
                f"The planner failed on the edit request {decision.text!r}: "
                f"{type(exc).__name__}: {said}. Nothing will execute."
            ) from None
        edited = _derive(edited, audit)
        _log(
            audit,
            "edit",
            from_digest=current.digest,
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


def _derive(plan: object, audit: AuditLog | None) -> Plan:
    try:
        return derive(plan)
    except ApprovalError as exc:
        digest = getattr(plan, "digest", None)
        _log(
            audit,
            "plan_refused",
            digest=digest if isinstance(digest, str) else None,
            error=str(exc),
        )
        raise


def _ground(ground: Grounder | None, plan: Plan) -> GroundedPlan | None:
    if ground is None:
        return None
    grounded = ground(_shown(plan))
    if type(grounded) is not GroundedPlan:
        raise ApprovalError(
            f"The grounding step returned {type(grounded).__name__}, not a GroundedPlan; "
            "nothing will execute."
        )
    try:
        own = GroundedPlan.model_validate_json(GroundedPlan.model_dump_json(grounded))
    except ValueError as exc:
        raise ApprovalError(f"The grounded plan is malformed: {exc}") from None
    if own.plan_digest != plan.digest or own.task != plan.task or len(own.steps) != len(plan.steps):
        raise ApprovalError("The grounded plan does not ground this plan; nothing will execute.")
    for step, bound in zip(plan.steps, own.steps, strict=True):
        if bound.primitive is not step.primitive:
            raise ApprovalError(
                f"Grounded step {bound.index} is {bound.primitive.value}, but the plan's is "
                f"{step.primitive.value}; nothing will execute."
            )
    return own


def _ask(approve: Approver, plan: Plan, grounded: GroundedPlan | None) -> object:
    """What the approver answers (not yet validated); ApprovalError if it fails."""
    review = getattr(approve, "review_grounded", None)
    with _approver_faults():
        if grounded is not None and callable(review):
            shown = GroundedPlan.model_validate_json(grounded.model_dump_json())
            return review(_shown(plan), shown)
        return approve(_shown(plan))


@contextlib.contextmanager
def _approver_faults() -> Iterator[None]:
    """An approver's exception as one ApprovalError naming it (its own ApprovalError stands;
    Ctrl-C and other BaseExceptions pass through)."""
    try:
        yield
    except ApprovalError:
        raise
    except Exception as exc:
        raise approver_failed(exc) from None


def _shown(plan: Plan) -> Plan:
    """A copy for others to hold: nothing they do to it reaches what the gate seals."""
    return Plan.model_validate_json(plan.model_dump_json())


def _grounded_record(grounded: GroundedPlan) -> dict[str, Any]:
    data = grounded.model_dump(mode="json", exclude={"image"})
    data["image"] = (
        None
        if grounded.image is None
        else {
            "camera": grounded.image.camera,
            "sha256": grounded.image.sha256,
        }
    )
    return data


def _pydantic(exc: ValidationError) -> str:
    errors = exc.errors()
    return str(errors[0]["msg"]) if errors else "the edit is malformed"


def _log(audit: AuditLog | None, event: str, **data: Any) -> None:
    if audit is not None:
        audit.record(event, **data)


def _notify(approve: object, message: str) -> None:
    notify = getattr(approve, "notify", None)
    if callable(notify):
        with _approver_faults():
            notify(message)
