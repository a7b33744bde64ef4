"""What the five tasks share: variation checks and MJCF snippets for their objects.

MJCF positions are world-frame metres, orientations are unit quaternions ``(w, x, y, z)``.
Object physics follow the settings seen to give stable friction grasps: elliptic cones are set
by the scene; every collidable object geom here has ``condim 4``, ``solref "0.01 1"``,
``solimp "0.95 0.99 0.001"`` and sliding friction 1.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hammr.colors import COLORS
from hammr.errors import InvalidInputError
from hammr.sim.scene import WORKSPACE_CENTRE
from hammr.sim.tasks.placement import LayoutFrame, yaw_quat

__all__ = [
    "CONTACT",
    "CUBE_MASS",
    "CUBE_SIZE",
    "NO_CONTACT",
    "check_variation",
    "cube_body",
    "fmt",
    "layout_frame",
    "other_colors",
    "rgba",
    "yaw_quat_str",
]

CUBE_SIZE = 0.05
"""Edge of every block, metres."""
CUBE_MASS = 0.125
"""Mass of every block, kg."""

CONTACT = 'condim="4" solref="0.01 1" solimp="0.95 0.99 0.001" friction="1 0.005 0.0001"'
"""MJCF attributes of a collidable object geom."""
NO_CONTACT = 'contype="0" conaffinity="0"'
"""MJCF attributes of a geom that nothing collides with (markers, visual detail)."""


def fmt(values: Sequence[float]) -> str:
    """Space-separated numbers for an MJCF attribute (6 decimals, no ``-0``)."""
    return " ".join(f"{(0.0 if abs(v) < 5e-7 else v):.6f}" for v in values)


def rgba(color: str | tuple[float, float, float], alpha: float = 1.0) -> str:
    """MJCF ``rgba`` string of an RLBench colour name or an RGB triple in ``[0, 1]``."""
    rgb = COLORS[color] if isinstance(color, str) else color
    return fmt((*rgb, alpha))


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


def yaw_quat_str(yaw: float) -> str:
    """MJCF ``quat`` of a rotation by ``yaw`` radians about +z."""
    return fmt(yaw_quat(yaw))


def cube_body(
    name: str,
    position: Sequence[float],
    yaw: float,
    color: str,
    size: float = CUBE_SIZE,
    mass: float = CUBE_MASS,
) -> str:
    """A free-floating cube: body ``name`` (origin at its centre), joint ``name_free``."""
    half = size / 2.0
    return (
        f'<body name="{name}" pos="{fmt(position)}" quat="{yaw_quat_str(yaw)}">'
        f'<freejoint name="{name}_free"/>'
        f'<geom name="{name}_geom" type="box" size="{fmt((half, half, half))}" '
        f'mass="{mass:.6f}" rgba="{rgba(color)}" {CONTACT}/>'
        "</body>"
    )


def layout_frame(yaw: float = 0.0) -> LayoutFrame:
    """The layout frame at the workspace centre on the table top, turned by ``yaw`` radians."""
    x, y, z = (float(v) for v in WORKSPACE_CENTRE)
    return LayoutFrame((x, y, z), yaw)
