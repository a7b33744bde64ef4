"""One small hierarchy of errors for hammr.

Every error carries a sentence that says what went wrong and what the caller may do instead.
Input errors also derive from :class:`ValueError`, state errors from :class:`RuntimeError`, so
callers that do not know hammr can still catch them by the usual built-in types.
"""

from __future__ import annotations

__all__ = [
    "ApprovalError",
    "AuditLogError",
    "BackendError",
    "EditError",
    "HammrError",
    "InputTooLargeError",
    "InvalidInputError",
    "MotionError",
    "PerceptionError",
    "PlanningError",
    "VariationError",
    "WorkspaceError",
]


class HammrError(Exception):
    """Base class of every error hammr raises on purpose."""


class InvalidInputError(HammrError, ValueError):
    """An argument is malformed or out of range (unknown name, NaN, wrong type, ...)."""


class InputTooLargeError(InvalidInputError):
    """A request, a line or a value is larger than hammr accepts (see hammr.operator.limits)."""


class AuditLogError(InvalidInputError):
    """The audit log cannot be written as it stands: it fails verification, was changed, cut,
    replaced or removed under its writer, or is no regular file; nothing was written."""


class WorkspaceError(InvalidInputError):
    """A commanded position lies outside the robot's reachable workspace."""


class VariationError(InvalidInputError):
    """The backend has no variation of the task that is asked for or that matches the plan."""


class PlanningError(HammrError, ValueError):
    """A command could not be turned into a plan (not understood, ambiguous, unsupported)."""


class EditError(HammrError, ValueError):
    """A requested plan edit is invalid; the plan is left unchanged."""


class ApprovalError(HammrError, PermissionError):
    """Execution was attempted without a valid approval of exactly this plan."""


class PerceptionError(HammrError, RuntimeError):
    """A named object could not be found or located; no position is guessed."""


class MotionError(HammrError, RuntimeError):
    """A motion or gripper step failed; execution halts at the first failure."""


class BackendError(HammrError, RuntimeError):
    """The robot backend is in the wrong state for the call (e.g. no task loaded)."""
