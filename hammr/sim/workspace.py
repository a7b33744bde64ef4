"""The region of base-frame positions the simulated arm's tool centre point can reach pointing down.

Measured for this arm (tool straight down, any yaw): a box, cut by a minimum horizontal distance
from the base axis (the arm cannot fold onto itself) and by a sphere around a point above the
base (the arm's reach). All in the robot base frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["DEFAULT_WORKSPACE", "Workspace"]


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
        min_radius: least horizontal distance from the base's z axis.
        reach_centre: ``(3,)`` centre of the reach sphere.
        reach_radius: radius of the reach sphere.
    """

    min: NDArray[np.float64] = field(default_factory=lambda: _array((-0.10, -0.80, 0.0)))
    max: NDArray[np.float64] = field(default_factory=lambda: _array((0.80, 0.80, 0.70)))
    min_radius: float = 0.20
    reach_centre: NDArray[np.float64] = field(default_factory=lambda: _array((0.0, 0.0, 0.15)))
    reach_radius: float = 0.80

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
        radius = float(np.hypot(p[0], p[1]))
        if radius < self.min_radius:
            problems.append(
                f"the horizontal distance from the base axis, {radius:.3f} m, is below "
                f"{self.min_radius:.2f} m"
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
        lo, hi, c = self.min, self.max, self.reach_centre
        return (
            f"x in [{lo[0]:.2f}, {hi[0]:.2f}] m, y in [{lo[1]:.2f}, {hi[1]:.2f}] m, "
            f"z in [{lo[2]:.2f}, {hi[2]:.2f}] m, at least {self.min_radius:.2f} m horizontally "
            f"from the base axis and within {self.reach_radius:.2f} m of "
            f"({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m (robot base frame)"
        )


DEFAULT_WORKSPACE = Workspace()
"""The workspace of the simulated Panda with its tool pointing down."""
