"""Random placement of objects on the table, RLBench style.

A task lays its objects out in a **layout frame**: a horizontal frame on the table top whose
origin and yaw are themselves random (see :class:`LayoutFrame`). Inside that frame objects are
sampled in rectangular boundaries:

* a boundary is picked with probability proportional to its area;
* the object gets a random yaw in ``[-pi, pi)``; x, y are uniform inside the boundary shrunk by
  the half extents of the yawed footprint, so the whole footprint lies inside;
* a sample is rejected when its footprint overlaps an object already placed (or a fixed
  obstacle) or its centre lies within ``min_distance`` of one;
* after ``max_tries`` rejections of one object the whole episode is resampled, at most
  ``max_resamples`` times.

Everything here is pure: the result is a function of the generator's state and the arguments.
Units are metres and radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.errors import InvalidInputError

__all__ = [
    "Boundary",
    "LayoutFrame",
    "Placement",
    "footprint_half_extents",
    "footprints_overlap",
    "place_objects",
    "random_yaw",
    "sample_points",
    "yaw_quat",
]


def random_yaw(rng: np.random.Generator) -> float:
    """A yaw drawn uniformly from ``[-pi, pi)``, radians."""
    return float(rng.uniform(-math.pi, math.pi))


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion ``(w, x, y, z)`` of a rotation by ``yaw`` radians about +z."""
    return (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))


def footprint_half_extents(size: tuple[float, float], yaw: float) -> tuple[float, float]:
    """Half extents along x and y of a ``size = (sx, sy)`` rectangle turned by ``yaw`` (m, rad)."""
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    hx, hy = size[0] / 2.0, size[1] / 2.0
    return (c * hx + s * hy, s * hx + c * hy)


def _corners(x: float, y: float, size: tuple[float, float], yaw: float) -> NDArray[np.float64]:
    hx, hy = size[0] / 2.0, size[1] / 2.0
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(local @ rot.T + np.array([x, y]), dtype=np.float64)


def footprints_overlap(a: Placement, b: Placement) -> bool:
    """Whether two oriented rectangular footprints intersect (separating axis test)."""
    ca = _corners(a.x, a.y, a.size, a.yaw)
    cb = _corners(b.x, b.y, b.size, b.yaw)
    for yaw in (a.yaw, b.yaw):
        for axis in (
            np.array([math.cos(yaw), math.sin(yaw)]),
            np.array([-math.sin(yaw), math.cos(yaw)]),
        ):
            pa, pb = ca @ axis, cb @ axis
            if pa.max() <= pb.min() or pb.max() <= pa.min():
                return False
    return True


@dataclass(frozen=True)
class Boundary:
    """An axis-aligned rectangle of the layout frame in which objects may be placed.

    Attributes:
        centre: ``(x, y)`` of the rectangle's centre in the layout frame, metres.
        size: ``(sx, sy)`` full extents along the layout frame's x and y, metres.
    """

    centre: tuple[float, float]
    size: tuple[float, float]

    def __post_init__(self) -> None:
        values = (*self.centre, *self.size)
        if not all(math.isfinite(v) for v in values):
            raise InvalidInputError(f"A boundary needs finite numbers, got {self}.")
        if self.size[0] <= 0.0 or self.size[1] <= 0.0:
            raise InvalidInputError(f"A boundary needs a positive size, got {self.size}.")

    @property
    def area(self) -> float:
        """Area of the rectangle, square metres."""
        return self.size[0] * self.size[1]

    def contains(self, placement: Placement, tolerance: float = 1e-9) -> bool:
        """Whether the whole footprint of ``placement`` lies inside this rectangle."""
        hx, hy = footprint_half_extents(placement.size, placement.yaw)
        return (
            abs(placement.x - self.centre[0]) + hx <= self.size[0] / 2.0 + tolerance
            and abs(placement.y - self.centre[1]) + hy <= self.size[1] / 2.0 + tolerance
        )


@dataclass(frozen=True)
class Placement:
    """Where one object stands in the layout frame.

    Attributes:
        x, y: centre of the footprint in the layout frame, metres.
        yaw: rotation of the object about +z relative to the layout frame, radians.
        size: ``(sx, sy)`` footprint in the object's own frame, metres.
    """

    x: float
    y: float
    yaw: float
    size: tuple[float, float]

    def distance_to(self, other: Placement) -> float:
        """Horizontal distance between the two centres, metres."""
        return math.hypot(self.x - other.x, self.y - other.y)


def _sample_one(
    rng: np.random.Generator,
    size: tuple[float, float],
    boundaries: Sequence[Boundary],
    probabilities: NDArray[np.float64],
    rotate: bool,
) -> Placement | None:
    boundary = boundaries[int(rng.choice(len(boundaries), p=probabilities))]
    yaw = random_yaw(rng) if rotate else 0.0
    hx, hy = footprint_half_extents(size, yaw)
    free_x = boundary.size[0] / 2.0 - hx
    free_y = boundary.size[1] / 2.0 - hy
    if free_x < 0.0 or free_y < 0.0:
        return None
    x = boundary.centre[0] + float(rng.uniform(-free_x, free_x))
    y = boundary.centre[1] + float(rng.uniform(-free_y, free_y))
    return Placement(x, y, yaw, size)


def place_objects(
    rng: np.random.Generator,
    sizes: Sequence[tuple[float, float]],
    boundaries: Sequence[Boundary],
    *,
    min_distance: float,
    obstacles: Sequence[Placement] = (),
    rotate: bool = True,
    max_tries: int = 100,
    max_resamples: int = 100,
) -> list[Placement]:
    """Place objects of footprints ``sizes`` one after another inside ``boundaries``.

    Args:
        rng: the episode's random generator (its state advances).
        sizes: ``(sx, sy)`` footprint of each object in its own frame, metres.
        boundaries: rectangles of the layout frame; each object lies wholly inside one.
        min_distance: least horizontal distance between the centres of any two objects
            (placed ones and ``obstacles``), metres.
        obstacles: fixed footprints that objects may neither overlap nor come within
            ``min_distance`` of.
        rotate: give each object a random yaw in ``[-pi, pi)``; otherwise yaw 0.
        max_tries: rejections of one object before the episode is resampled.
        max_resamples: episode resamples before giving up.

    Returns:
        One :class:`Placement` per size, in order.

    Raises:
        InvalidInputError: on empty boundaries, a negative distance, or when no valid
            placement was found (the boundaries are too small for the objects).
    """
    if not boundaries:
        raise InvalidInputError("place_objects needs at least one boundary.")
    if not math.isfinite(min_distance) or min_distance < 0.0:
        raise InvalidInputError(f"min_distance must be finite and >= 0, got {min_distance}.")
    if max_tries < 1 or max_resamples < 1:
        raise InvalidInputError("max_tries and max_resamples must be at least 1.")
    for size in sizes:
        if len(size) != 2 or not all(math.isfinite(v) and v > 0.0 for v in size):
            raise InvalidInputError(f"Each footprint must be two positive sizes, got {size}.")
    areas = np.array([b.area for b in boundaries], dtype=np.float64)
    probabilities = areas / areas.sum()

    for _ in range(max_resamples):
        placed: list[Placement] = []
        for size in sizes:
            for _ in range(max_tries):
                candidate = _sample_one(rng, size, boundaries, probabilities, rotate)
                if candidate is None:
                    continue
                others = [*obstacles, *placed]
                if all(
                    candidate.distance_to(o) >= min_distance
                    and not footprints_overlap(candidate, o)
                    for o in others
                ):
                    placed.append(candidate)
                    break
            else:
                break
        if len(placed) == len(sizes):
            return placed
    raise InvalidInputError(
        f"Could not place {len(sizes)} objects with min_distance {min_distance} m in "
        f"{len(boundaries)} boundaries after {max_resamples} resamples; enlarge the boundaries "
        "or place fewer objects."
    )


def sample_points(
    rng: np.random.Generator,
    low: Sequence[float],
    high: Sequence[float],
    count: int,
    *,
    min_distance: float,
    max_tries: int = 100,
    max_resamples: int = 100,
) -> NDArray[np.float64]:
    """``(count, D)`` points uniform in the box ``[low, high]``, pairwise ``>= min_distance`` apart.

    Rejection and resampling as in :func:`place_objects`; distances are Euclidean in all
    ``D`` dimensions (metres).
    """
    lo = np.asarray(low, dtype=np.float64)
    hi = np.asarray(high, dtype=np.float64)
    if lo.shape != hi.shape or lo.ndim != 1 or not np.all(np.isfinite(lo) & np.isfinite(hi)):
        raise InvalidInputError("low and high must be finite vectors of the same length.")
    if np.any(hi < lo):
        raise InvalidInputError(f"Every high bound must be >= its low bound, got {lo}, {hi}.")
    if count < 0 or min_distance < 0.0:
        raise InvalidInputError("count and min_distance must be >= 0.")
    for _ in range(max_resamples):
        points: list[NDArray[np.float64]] = []
        for _ in range(count):
            for _ in range(max_tries):
                p = rng.uniform(lo, hi)
                if all(float(np.linalg.norm(p - q)) >= min_distance for q in points):
                    points.append(p)
                    break
            else:
                break
        if len(points) == count:
            return np.array(points, dtype=np.float64).reshape(count, lo.size)
    raise InvalidInputError(
        f"Could not sample {count} points {min_distance} m apart in the box {lo}..{hi}."
    )


@dataclass(frozen=True)
class LayoutFrame:
    """A horizontal frame on the table: ``origin`` (world, metres) turned by ``yaw`` about +z.

    Tasks sample positions in this frame and convert them to the world frame with
    :meth:`to_world`; yaws add.
    """

    origin: tuple[float, float, float]
    yaw: float = 0.0

    def to_world(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """World position of the layout-frame point ``(x, y, z)``; z is height above origin."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (
            self.origin[0] + c * x - s * y,
            self.origin[1] + s * x + c * y,
            self.origin[2] + z,
        )

    def world_yaw(self, yaw: float) -> float:
        """World yaw of an object at ``yaw`` in the layout frame, wrapped to ``[-pi, pi)``."""
        return wrap_angle(self.yaw + yaw)
