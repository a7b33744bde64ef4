"""Used once: the register of approvals an execution has already taken.

An approval (a plan's :class:`~hammr.approval.ApprovedPlan`, a recovery's
:class:`~hammr.approval.ApprovedRecovery`) carries a random serial made when it was sealed.
The executor that starts first *takes* it (:meth:`Uses.take`): under one lock the serial is
looked up and marked used, so of two executions sent at once, from one thread or several,
exactly one proceeds and every other is refused with :class:`~hammr.errors.ApprovalError`
before anything moves. Reading an approval (its plan, its digest, :func:`require_approval`)
takes nothing.

A serial is forgotten only when its approval object is gone (nothing can present it again),
so the register holds one short string per live approval.
"""

from __future__ import annotations

import threading
import weakref

from hammr.errors import ApprovalError

__all__ = ["Uses"]


class Uses:
    """Serials of approvals already taken by an execution, checked and set atomically.

    Args:
        what: the approval in words, for the refusal ("plan", "recovery").
    """

    __slots__ = ("_lock", "_used", "_what")

    def __init__(self, what: str) -> None:
        self._what = what
        self._lock = threading.Lock()
        self._used: set[str] = set()

    def forget_with(self, approval: object, serial: str) -> None:
        """Forget ``serial`` once ``approval`` (the object that carries it) is collected."""
        weakref.finalize(approval, self._forget, serial)

    def take(self, serial: str) -> None:
        """Mark ``serial`` used; the first call for a serial returns, every later one raises.

        Raises:
            ApprovalError: the approval was already taken by an execution (nothing moves).
        """
        with self._lock:
            if serial in self._used:
                raise ApprovalError(
                    f"This approval was already used: an approved {self._what} runs once. "
                    f"Approve the {self._what} again to run it again; nothing moves."
                )
            self._used.add(serial)

    def used(self, serial: str) -> bool:
        """Whether an execution has taken ``serial``."""
        with self._lock:
            return serial in self._used

    def _forget(self, serial: str) -> None:
        with self._lock:
            self._used.discard(serial)
