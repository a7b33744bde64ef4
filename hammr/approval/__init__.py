"""The approval gate: nothing moves without approval of exactly the plan that runs.

A caller supplies ``approve: Callable[[Plan], Decision]``. :func:`request_approval` derives the
plan from its task spec and recorded edits (anything the templates do not rebuild is refused
before anyone is asked), shows it (grounded in the scene when a grounding is given), loops
through edit requests, and on approval returns an :class:`ApprovedPlan`: a seal that only the
gate creates. Whatever executes calls :func:`require_approval` and runs from the seal's private
snapshot (:meth:`ApprovedPlan.snapshot`), re-checked before every step.

One module each: :mod:`.decision` (Decision, approvers), :mod:`.derive` (derive, don't trust),
:mod:`.seal` (ApprovedPlan, the snapshot), :mod:`.gate` (the loop), :mod:`.console` (the console
approver), :mod:`.policies` (auto_approve, always_approve), :mod:`.recovery` (after a halt: a
new small plan that needs its own approval). What the seal can and cannot stop:
docs/approval.md.
"""

from __future__ import annotations

from hammr.approval.console import ConsoleApprover
from hammr.approval.decision import Approver, Decision, GroundedApprover
from hammr.approval.derive import derive
from hammr.approval.gate import MAX_ROUNDS, Grounder, request_approval
from hammr.approval.policies import ALWAYS_APPROVE_NAME, always_approve, auto_approve
from hammr.approval.recovery import (
    ApprovedRecovery,
    RecoveryPlan,
    approve_recovery,
    propose_recovery,
    require_recovery,
    take_recovery,
)
from hammr.approval.seal import ApprovedPlan, SealedPlan, require_approval

__all__ = [
    "ALWAYS_APPROVE_NAME",
    "MAX_ROUNDS",
    "ApprovedPlan",
    "ApprovedRecovery",
    "Approver",
    "ConsoleApprover",
    "Decision",
    "GroundedApprover",
    "Grounder",
    "RecoveryPlan",
    "SealedPlan",
    "always_approve",
    "approve_recovery",
    "auto_approve",
    "derive",
    "propose_recovery",
    "request_approval",
    "require_approval",
    "require_recovery",
    "take_recovery",
]
