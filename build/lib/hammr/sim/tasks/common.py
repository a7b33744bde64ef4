"""What the tasks share: variation checks, colour picks, cubes and the layout frame.

Positions are world-frame metres, orientations unit quaternions ``(w, x, y, z)``. Objects are
:class:`hammr.sim.parts.Body` values; collidable geoms get the grasp contact settings there.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hammr.colors import COLORS
from hammr.errors import InvalidInputError
from hammr.sim.parts import Body, Geom, Joint
from hammr.sim.randomize import Randomizer
from hammr.sim.scene import WORKSPACE_CENTRE
from hammr.sim.tasks.placement import LayoutFrame, yaw_quat

__all__ = [
    "CUBE_MASS",
    "CUBE_SIZE",
    "check_variation",
    "cube_body",
    "cube_mass",
    "layout_frame",
    "other_colors",
    "shade",
    "vec3",
]

CUBE_SIZE = 0.05
"""Nominal edge of every block, metres (a randomised world draws 4-6 cm)."""
CUBE_MASS = 0.125
"""Mass of a nominal block, kg (other edges keep its density)."""


def vec3(values: Sequence[float]) -> tuple[float, float, float]:
    """Three floats (metres) from any sequence of three numbers."""
    return (float(values[0]), float(values[1]), float(values[2]))


def cube_mass(size: float) -> float:
    """Mass of a block of edge ``size`` m with the nominal block's density, kg."""
    return CUBE_MASS * (size / CUBE_SIZE) ** 3


def check_variation(task_name: str, variation: object, num_variations: int) -> int:
    """Return ``variation`` as an int after checking it lies in ``[0, num_variations)``.

    Raises:
        InvalidInputError: for a non-integer (``bool`` included) or out-of-range variation.
    """
    if isinstance(variation, bool) or not isinstance(variation, (int, np.integer)):
        raise InvalidInputError(
            f"Task {task_name!r} needs an integer variation in [0, {num_variations}), "
            f"got {variation!r}."
        )
    index = int(variation)
    if not 0 <= index < num_variations:
        raise InvalidInputError(
            f"Task {task_name!r} has variations 0..{num_variations - 1}, got {index}."
        )
    return index


def other_colors(rng: np.random.Generator, exclude: str, count: int) -> list[str]:
    """``count`` distinct RLBench colour names other than ``exclude``, drawn from ``rng``."""
    names = [c for c in COLORS if c != exclude]
    picks = rng.choice(len(names), size=count, replace=False)
    return [names[int(i)] for i in picks]


def cube_body(
    name: str,
    position: Sequence[float],
    yaw: float,
    rgba: tuple[float, float, float, float],
    size: float = CUBE_SIZE,
) -> Body:
    """A free-floating cube of edge ``size`` m: body ``name`` (origin at its centre), joint
    ``name_free``, geom ``name_geom``, the nominal block's density."""
    half = size / 2.0
    return Body(
        name=name,
        pos=vec3(position),
        quat=yaw_quat(yaw),
        joints=(Joint(f"{name}_free"),),
        geoms=(Geom(f"{name}_geom", "box", (half, half, half), rgba, mass=cube_mass(size)),),
    )


def layout_frame(yaw: float = 0.0) -> LayoutFrame:
    """The layout frame at the workspace centre on the table top, turned by ``yaw`` radians."""
    x, y, z = (float(v) for v in WORKSPACE_CENTRE)
    return LayoutFrame((x, y, z), yaw)


def shade(randomizer: Randomizer | None, color: str) -> tuple[float, float, float, float]:
    """The RGBA of named ``color`` in this episode (a shade of it when randomising)."""
    return (randomizer or _NOMINAL).rgba(color)


_NOMINAL = Randomizer(None)
