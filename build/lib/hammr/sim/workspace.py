"""The regions of base-frame positions the simulated arm's tool centre point can reach.

:data:`DEFAULT_WORKSPACE` is where it reaches pointing straight down; :data:`TILTED_REACH` is
where it reaches with the approach tilted up to :data:`MAX_TILT` towards or away from the base
(measured by probing the arm's inverse kinematics from the home posture; see
:func:`hammr.sim.reach_map.measure_envelope`).

The top-down region:

Measured for this arm (tool straight down, yaws 0, +-pi/4 and pi/2, each move started from the
home posture): a box, less an inner sphere the arm cannot fold into, cut by an outer sphere (the
arm's reach). All in the robot base frame, metres. Measured boundary (horizontal radius at
height z): outer 0.78 m up to z = 0.3, 0.74 at 0.4, 0.69 at 0.5, 0.61 at 0.6, 0.50 at 0.7; inner
0.21 at z = 0.015 (0.11 sideways), 0.25 at 0.1, 0.16 at 0.3, 0.08 at 0.4, none from 0.5 up.
Tool positions closer than about 12 mm above the table top are refused at run time by the
collision avoidance (the fingertips reach 9 mm below the tool centre point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["DEFAULT_WORKSPACE", "MAX_TILT", "TILTED_REACH", "ReachEnvelope", "Workspace"]


def _array(values: tuple[float, float, float]) -> NDArray[np.float64]:
    out = np.array(values, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Workspace:
    """Reachable tool positions, robot base frame, metres.

    Attributes:
        min: ``(3,)`` lower corner of the bounding box.
        max: ``(3,)`` upper corner of the bounding box.
        inner_centre: ``(3,)`` centre of the sphere the tool cannot enter (arm folded).
        inner_radius: radius of that sphere.
        reach_centre: ``(3,)`` centre of the reach sphere.
        reach_radius: radius of the reach sphere.
    """

    min: NDArray[np.float64] = field(default_factory=lambda: _array((-0.10, -0.80, 0.0)))
    max: NDArray[np.float64] = field(default_factory=lambda: _array((0.80, 0.80, 0.70)))
    inner_centre: NDArray[np.float64] = field(default_factory=lambda: _array((0.0, 0.0, 0.15)))
    inner_radius: float = 0.27
    reach_centre: NDArray[np.float64] = field(default_factory=lambda: _array((0.0, 0.0, 0.10)))
    reach_radius: float = 0.78

    def violations(self, position: NDArray[np.float64]) -> list[str]:
        """Sentences naming each bound ``position`` (base frame, m) breaks; empty when inside."""
        p = np.asarray(position, dtype=float)
        problems = []
        for axis, name in enumerate("xyz"):
            if not self.min[axis] <= p[axis] <= self.max[axis]:
                problems.append(
                    f"{name} = {p[axis]:.3f} m is outside [{self.min[axis]:.2f}, "
                    f"{self.max[axis]:.2f}] m"
                )
        inner = float(np.linalg.norm(p - self.inner_centre))
        if inner < self.inner_radius:
            c = self.inner_centre
            problems.append(
                f"it is {inner:.3f} m from ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m, closer to the "
                f"base than {self.inner_radius:.2f} m"
            )
        reach = float(np.linalg.norm(p - self.reach_centre))
        if reach > self.reach_radius:
            c = self.reach_centre
            problems.append(
                f"the distance from ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m, {reach:.3f} m, "
                f"exceeds the reach of {self.reach_radius:.2f} m"
            )
        return problems

    def contains(self, position: NDArray[np.float64]) -> bool:
        """Whether ``position`` (base frame, m) is inside the workspace."""
        return not self.violations(position)

    def describe(self) -> str:
        """One sentence stating the bounds."""
        lo, hi, c, i = self.min, self.max, self.reach_centre, self.inner_centre
        return (
            f"x in [{lo[0]:.2f}, {hi[0]:.2f}] m, y in [{lo[1]:.2f}, {hi[1]:.2f}] m, "
            f"z in [{lo[2]:.2f}, {hi[2]:.2f}] m, within {self.reach_radius:.2f} m of "
            f"({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m and at least {self.inner_radius:.2f} m "
            f"from ({i[0]:.2f}, {i[1]:.2f}, {i[2]:.2f}) m (robot base frame)"
        )


DEFAULT_WORKSPACE = Workspace()
"""The workspace of the simulated Panda with its tool pointing down."""


MAX_TILT = math.radians(45.0)
"""Largest angle between the tool's approach direction and straight down that the simulated
arm accepts, radians."""


@dataclass(frozen=True)
class ReachEnvelope:
    """Tool positions reachable with some approach tilted at most ``max_tilt`` (base frame, m).

    A position at height ``z`` above the base is inside when its horizontal distance from the
    base's vertical axis lies in ``[inner(z), outer(z)]``, interpolated linearly between the
    measured ``heights`` (and outside below the first or above the last height).

    Attributes:
        heights: increasing heights above the base (table top), m.
        inner: smallest reachable horizontal radius at each height, m.
        outer: largest reachable horizontal radius at each height, m.
        max_tilt: the tilt the envelope was measured with, rad.
    """

    heights: tuple[float, ...]
    inner: tuple[float, ...]
    outer: tuple[float, ...]
    max_tilt: float

    def bounds(self, z: float) -> tuple[float, float] | None:
        """``(inner, outer)`` radii at height ``z`` (m), or ``None`` outside the heights."""
        if not self.heights[0] <= z <= self.heights[-1]:
            return None
        return (
            float(np.interp(z, self.heights, self.inner)),
            float(np.interp(z, self.heights, self.outer)),
        )

    def violation(self, position: NDArray[np.float64], margin: float = 0.0) -> str | None:
        """Why ``position`` (base frame, m) is outside the envelope shrunk by ``margin`` m, or
        ``None`` when inside."""
        p = np.asarray(position, dtype=float)
        bounds = self.bounds(float(p[2]))
        if bounds is None:
            return (
                f"its height {p[2]:.3f} m is outside [{self.heights[0]:.3f}, "
                f"{self.heights[-1]:.3f}] m"
            )
        r = float(math.hypot(p[0], p[1]))
        lo, hi = bounds[0] + margin, bounds[1] - margin
        if r < lo:
            return f"it is {r:.3f} m from the base axis, closer than {lo:.3f} m at that height"
        if r > hi:
            return f"it is {r:.3f} m from the base axis, beyond {hi:.3f} m at that height"
        return None

    def contains(self, position: NDArray[np.float64], margin: float = 0.0) -> bool:
        """Whether ``position`` (base frame, m) lies inside the envelope shrunk by ``margin``."""
        return self.violation(position, margin) is None


TILTED_REACH = ReachEnvelope(
    heights=(0.012, 0.062, 0.112, 0.162, 0.212, 0.262, 0.312, 0.362, 0.412, 0.462, 0.512),
    inner=(0.125, 0.125, 0.125, 0.125, 0.125, 0.125, 0.10, 0.075, 0.05, 0.05, 0.05),
    outer=(0.80, 0.875, 0.875, 0.90, 0.90, 0.90, 0.90, 0.875, 0.875, 0.85, 0.85),
    max_tilt=MAX_TILT,
)
"""Where the simulated arm's tool centre point reaches with a tilt of at most ``MAX_TILT``
(probed from the home posture every 2.5 cm of radius and 5 cm of height, tilts 0, 15, 30 and
45 degrees towards and away from the base, rounded inwards to the probe grid)."""
