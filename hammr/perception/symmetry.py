"""How far one object has turned between two looks, modulo its symmetry (radians about +z of the
robot base frame).

Perception reports a prism's yaw as the direction of its footprint's first side from +x
(:class:`~hammr.perception.localize.Pose`: ``size[0]`` lies along it), a cube's wrapped into
``[-pi/4, pi/4)``, and no yaw (``None``) for round objects. Which side is reported first is the
minimum-area rectangle's choice, not the object's, so two looks at one unmoved object may give
yaws a quarter turn apart with the sides swapped. The turn between two looks is therefore read
from the footprint, not from the numbers:

* a cube, or a footprint whose sides are alike (within :data:`SQUARE_SHARE`), looks the same
  every quarter turn: the turn is the yaw difference wrapped into ``[-pi/4, pi/4)``;
* an oblong footprint looks the same every half turn: the turn is the difference of its long
  sides' directions wrapped into ``[-pi/2, pi/2)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hammr.angles import wrap_angle
from hammr.perception.localize import ROUND_KINDS

__all__ = ["SQUARE_SHARE", "footprint_period", "footprint_turn"]

SQUARE_SHARE = 0.15
"""A footprint whose sides differ by less than this share of the longer one counts as square:
its yaw repeats every quarter turn. Depth noise moves a side by a few millimetres, a few per
cent of a graspable object, so a square's sides never read farther apart than this, and an
object this much longer one way than the other is held to its long side's direction."""


def _square(size: Sequence[float]) -> bool:
    a, b = abs(float(size[0])), abs(float(size[1]))
    return abs(a - b) < SQUARE_SHARE * max(a, b)


def footprint_period(kind: str | None, *sizes: Sequence[float]) -> float | None:
    """After how much of a turn (rad) a footprint of ``kind`` with extents ``sizes`` (each at
    least ``(x, y)``, m; one per look) looks the same: ``pi / 2`` for a cube or when any look
    finds its sides alike, else ``pi``; ``None`` for a round kind (no yaw)."""
    if kind in ROUND_KINDS:
        return None
    if kind == "cube" or any(_square(s) for s in sizes):
        return math.pi / 2
    return math.pi


def footprint_turn(
    kind: str | None,
    yaw_a: float | None,
    size_a: Sequence[float],
    yaw_b: float | None,
    size_b: Sequence[float],
) -> float | None:
    """The smallest turn about +z (rad, ``>= 0``) that takes footprint ``a`` (its first side's
    yaw ``yaw_a``, its extents ``size_a``) onto footprint ``b`` of the same object of ``kind``,
    modulo the footprint's symmetry (:func:`footprint_period`); ``None`` when either has no yaw
    (a round object). A non-finite yaw gives NaN, which no tolerance holds."""
    if yaw_a is None or yaw_b is None:
        return None
    period = footprint_period(kind, size_a, size_b)
    if period is None:
        return None
    if period == math.pi:  # oblong: compare the long sides' directions
        yaw_a = _long_side(yaw_a, size_a)
        yaw_b = _long_side(yaw_b, size_b)
    return abs(wrap_angle(float(yaw_b) - float(yaw_a), period))


def _long_side(yaw: float, size: Sequence[float]) -> float:
    """The direction (rad) of the longer side of a footprint whose first side lies at ``yaw``."""
    return float(yaw) if abs(float(size[0])) >= abs(float(size[1])) else float(yaw) + math.pi / 2
