"""Manual sessions: raw moves and gripper actions an operator allowed inside a box, at a cap.

Outside a plan, a client may move the tool only while the operator has opened a manual session:
every commanded tool position must lie inside the session's box (robot base frame, metres) and
every move runs at no more than the session's speed cap (m/s; faster requests are slowed to the
cap; a cap below :data:`~hammr.operator.limits.MIN_SPEED` is refused). A session may expire
after a number of seconds.
"""

from __future__ import annotations

import datetime as _dt
import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hammr.errors import ApprovalError, InvalidInputError
from hammr.operator.limits import MIN_SPEED

__all__ = ["Bounds", "ManualSession"]


@dataclass(frozen=True)
class Bounds:
    """An axis-aligned box of tool positions, robot base frame, metres (inclusive).

    Attributes:
        low: ``(x, y, z)`` lower corner.
        high: ``(x, y, z)`` upper corner.
    """

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    def __post_init__(self) -> None:
        for label, corner in (("low", self.low), ("high", self.high)):
            if (
                not isinstance(corner, tuple)
                or len(corner) != 3
                or not all(_finite(v) for v in corner)
            ):
                raise InvalidInputError(f"bounds {label} must be three finite numbers (m).")
        if not all(lo < hi for lo, hi in zip(self.low, self.high, strict=True)):
            raise InvalidInputError(
                f"bounds low {self.low} must be below high {self.high} on every axis (m)."
            )

    @classmethod
    def parse(cls, text: str) -> Bounds:
        """``"x0:x1,y0:y1,z0:z1"`` (metres) -> Bounds; InvalidInputError when malformed."""
        try:
            pairs = [part.split(":") for part in text.split(",")]
            if len(pairs) != 3 or any(len(p) != 2 for p in pairs):
                raise ValueError
            low = tuple(float(p[0]) for p in pairs)
            high = tuple(float(p[1]) for p in pairs)
        except (AttributeError, ValueError):
            raise InvalidInputError(
                f"Bounds must read 'x0:x1,y0:y1,z0:z1' in metres, got {text!r}."
            ) from None
        return cls(low, high)  # type: ignore[arg-type]

    def violations(self, position: NDArray[np.float64]) -> list[str]:
        """Sentences naming each bound ``position`` breaks; empty when inside."""
        out = []
        for axis, name in enumerate("xyz"):
            value = float(position[axis])
            if not self.low[axis] <= value <= self.high[axis]:
                out.append(
                    f"{name} = {value:.3f} m is outside [{self.low[axis]:g}, {self.high[axis]:g}] m"
                )
        return out

    def to_dict(self) -> dict[str, list[float]]:
        """Plain data: ``{"low": [...], "high": [...]}`` (m)."""
        return {"low": list(self.low), "high": list(self.high)}


@dataclass(frozen=True)
class ManualSession:
    """An operator's permission for raw moves inside ``bounds`` at up to ``speed_cap``.

    Attributes:
        bounds: where the tool centre point may be commanded (base frame, m).
        speed_cap: the highest tool speed of a move, m/s.
        approver: the operator who opened it.
        holder: the controller it is for, or ``None`` for whoever holds the robot.
        expires: ``time.monotonic()`` deadline, or ``None`` for no deadline.
        opened_at: when it was opened, UTC.
    """

    bounds: Bounds
    speed_cap: float
    approver: str
    holder: str | None = None
    expires: float | None = None
    opened_at: _dt.datetime = field(default_factory=lambda: _dt.datetime.now(_dt.timezone.utc))

    def __post_init__(self) -> None:
        if not isinstance(self.bounds, Bounds):
            raise InvalidInputError("A manual session needs Bounds.")
        if not _finite(self.speed_cap) or not self.speed_cap >= MIN_SPEED:
            raise InvalidInputError(
                f"speed_cap must be a number of m/s from {MIN_SPEED:g} (the slowest move that "
                f"ends in reasonable time), got {self.speed_cap!r}."
            )
        if not isinstance(self.approver, str) or not self.approver.strip():
            raise InvalidInputError("A manual session must name the operator who opened it.")

    @classmethod
    def open(
        cls,
        bounds: Bounds,
        speed_cap: float,
        approver: str,
        *,
        holder: str | None = None,
        duration: float | None = None,
    ) -> ManualSession:
        """A session from now, lasting ``duration`` seconds (``None``: until closed)."""
        if duration is not None and (not _finite(duration) or duration <= 0):
            raise InvalidInputError(f"duration must be positive seconds, got {duration!r}.")
        expires = None if duration is None else time.monotonic() + float(duration)
        return cls(bounds, float(speed_cap), approver.strip(), holder, expires)

    @property
    def expired(self) -> bool:
        """Whether the session's time is up."""
        return self.expires is not None and time.monotonic() > self.expires

    def check(self, who: str, position: NDArray[np.float64], speed: float) -> float:
        """The speed to move at, after checking that ``who`` may move to ``position``.

        Args:
            who: the controller asking.
            position: ``(3,)`` tool goal, base frame, m.
            speed: the requested speed, m/s (the backend's default when none was asked).

        Returns:
            ``min(speed, speed_cap)``.

        Raises:
            ApprovalError: the session expired, is another controller's, or the goal lies
                outside its bounds; nothing moves.
        """
        self.check_holder(who)
        problems = self.bounds.violations(position)
        if problems:
            raise ApprovalError(
                f"The goal {np.round(position, 4).tolist()} m lies outside the operator's "
                f"manual-session bounds: {'; '.join(problems)}. Nothing moved."
            )
        return min(float(speed), self.speed_cap)

    def check_holder(self, who: str) -> None:
        """ApprovalError unless the session is live and open to ``who``."""
        if self.expired:
            raise ApprovalError(
                "The operator's manual session has expired; ask the operator for a new one. "
                "Nothing moved."
            )
        if self.holder is not None and self.holder != who:
            raise ApprovalError(
                f"The operator's manual session is for {self.holder}, not {who}. Nothing moved."
            )

    def to_dict(self) -> dict[str, object]:
        """Plain data for logs and tool results."""
        left = None if self.expires is None else max(0.0, self.expires - time.monotonic())
        return {
            "bounds": self.bounds.to_dict(),
            "speed_cap": self.speed_cap,
            "approver": self.approver,
            "holder": self.holder,
            "seconds_left": None if left is None else round(left, 1),
            "opened_at": self.opened_at.isoformat(),
        }


def _finite(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
