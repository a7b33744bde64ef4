"""ControlLease: one controller per robot at a time, and who holds it.

A controller is whoever may load tasks and move the robot now: an MCP client, a browser
console, the operator. The first to act claims the robot; others are refused with the
holder's name until it is released. The operator may take the robot over at any time
(:meth:`ControlLease.take_over`); stopping is never refused to anyone.
"""

from __future__ import annotations

import threading

from hammr.errors import HammrError, InvalidInputError

__all__ = ["ControlError", "ControlLease"]


class ControlError(HammrError, PermissionError):
    """Another controller holds the robot; the call changed nothing."""


class ControlLease:
    """Who controls one robot (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._holder: str | None = None

    @property
    def holder(self) -> str | None:
        """The controller's name, or ``None`` when the robot is free."""
        return self._holder

    def claim(self, who: str) -> None:
        """Take the robot if it is free (or already held by ``who``).

        Raises:
            ControlError: someone else holds it.
            InvalidInputError: ``who`` is not a non-empty name.
        """
        name = _name(who)
        with self._lock:
            if self._holder not in (None, name):
                raise ControlError(
                    f"The robot is controlled by {self._holder}; {name} may not move it until "
                    "that controller releases it or the operator hands it over."
                )
            self._holder = name

    def release(self, who: str) -> bool:
        """Give the robot up if ``who`` holds it; returns whether it was released."""
        name = _name(who)
        with self._lock:
            if self._holder != name:
                return False
            self._holder = None
            return True

    def take_over(self, who: str) -> str | None:
        """Give the robot to ``who`` whoever holds it (an operator's act); returns the
        previous holder."""
        name = _name(who)
        with self._lock:
            previous, self._holder = self._holder, name
            return previous


def _name(who: object) -> str:
    if not isinstance(who, str) or not who.strip():
        raise InvalidInputError("A controller must be named by a non-empty string.")
    return who.strip()
