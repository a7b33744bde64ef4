"""The reachability rule of every layout: resample only where the arm could not work it.

As RLBench resets and resamples an episode whose waypoints its Panda cannot reach, a task here
lists the **work points** of a layout (world frame, metres): where the tool centre point must
go to solve the episode (a grasp point and the column above it, a button's cap, the point above
a bin, ...). A layout is accepted when every work point, converted to the robot base frame
(``world - scene.ROBOT_BASE_POS``; the base axes are the world's), lies inside the region the
arm reaches with its tool tilted up to ``hammr.sim.workspace.MAX_TILT``
(``hammr.sim.workspace.TILTED_REACH``) shrunk by ``REACH_MARGIN``; otherwise the task draws a
new layout from the same generator. Distractors need no work points.

A task whose episode needs only some of several objects (StackBlocks stacks N of its four
blocks) lists them under ``info["work_options"] = (needed, (points of option 1, ...))``: the
layout is accepted when at least ``needed`` options have all their points reachable.

The accepted layout records how many layouts were drawn for it under ``info["layout_draws"]``
(the evaluation reads it through the simulator's ground truth; agents never see it).

Everything here is pure: the accepted layout is a function of the generator's state.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from typing import cast

import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError
from hammr.sim.scene import ROBOT_BASE_POS
from hammr.sim.tasks.base import Layout
from hammr.sim.tasks.placement import LayoutFrame, Placement
from hammr.sim.workspace import DEFAULT_WORKSPACE, TILTED_REACH, ReachEnvelope

__all__ = [
    "LAYOUT_DRAWS",
    "REACH_MARGIN",
    "ROBOT_FOOTPRINT",
    "WORK_COLUMN",
    "column",
    "reachable",
    "robot_obstacle",
    "sample_reachable",
    "to_base",
    "unreachable_points",
    "work_points",
    "workable",
]

REACH_MARGIN = 0.01
"""How far inside the reach envelope's radial bounds a work point must lie, m."""
LAYOUT_DRAWS = "layout_draws"
"""``Layout.info`` key: how many layouts were drawn before this one was kept."""
WORK_COLUMN = 0.20
"""Height of the column above a grasp or press point that the tool must be able to work in
(its approach and lift), metres."""
ROBOT_FOOTPRINT = 0.16
"""Side of the square on the table that the robot's pedestal stands on (its base link is a
0.075 m radius cylinder), centred on the base, metres."""
_COLUMN_STEP = 0.025
MAX_RESAMPLES = 2000
"""Layouts drawn before a task gives up (a task whose boundaries lie out of reach)."""


def robot_obstacle(frame: LayoutFrame) -> Placement:
    """The robot pedestal's footprint in the layout frame ``frame``: objects are placed clear
    of it, as RLBench rejects a placement that collides with anything (the robot included)."""
    c, s = np.cos(frame.yaw), np.sin(frame.yaw)
    dx = float(ROBOT_BASE_POS[0]) - frame.origin[0]
    dy = float(ROBOT_BASE_POS[1]) - frame.origin[1]
    x, y = c * dx + s * dy, -s * dx + c * dy
    return Placement(float(x), float(y), float(-frame.yaw), (ROBOT_FOOTPRINT, ROBOT_FOOTPRINT))


def to_base(point: Sequence[float]) -> NDArray[np.float64]:
    """Robot base-frame position of the world point ``point`` (metres)."""
    return np.asarray(point, dtype=float) - np.asarray(ROBOT_BASE_POS, dtype=float)


def column(point: Sequence[float], height: float = WORK_COLUMN) -> list[tuple[float, float, float]]:
    """World points from ``point`` straight up to ``height`` m above it, every 2.5 cm."""
    x, y, z = (float(v) for v in point)
    steps = max(1, int(np.ceil(height / _COLUMN_STEP - 1e-9)))
    return [(x, y, z + height * i / steps) for i in range(steps + 1)]


def unreachable_points(
    points: Iterable[Sequence[float]], envelope: ReachEnvelope = TILTED_REACH
) -> list[tuple[float, float, float]]:
    """The world points among ``points`` whose base-frame positions lie outside ``envelope``
    shrunk by ``REACH_MARGIN``."""
    out = []
    for p in points:
        if not envelope.contains(to_base(p), REACH_MARGIN):
            out.append((float(p[0]), float(p[1]), float(p[2])))
    return out


def reachable(points: Iterable[Sequence[float]], envelope: ReachEnvelope = TILTED_REACH) -> bool:
    """Whether every world point of ``points`` lies inside ``envelope`` (base frame)."""
    return not unreachable_points(points, envelope)


def work_points(layout: Layout) -> tuple[tuple[float, float, float], ...]:
    """The world-frame work points a layout lists under ``info["work_points"]``."""
    points = layout.info.get("work_points", ())
    return tuple((float(p[0]), float(p[1]), float(p[2])) for p in points)  # type: ignore[attr-defined]


def workable(layout: Layout, envelope: ReachEnvelope = TILTED_REACH) -> bool:
    """Whether the arm can work ``layout``: all its work points, and at least the needed number
    of its work options, are reachable."""
    if not reachable(work_points(layout), envelope):
        return False
    options = layout.info.get("work_options")
    if options is None:
        return True
    needed, groups = cast("tuple[int, Sequence[Sequence[Sequence[float]]]]", options)
    return sum(1 for group in groups if reachable(group, envelope)) >= int(needed)


def sample_reachable(
    task_name: str, draw: Callable[[], Layout], *, max_resamples: int = MAX_RESAMPLES
) -> Layout:
    """Call ``draw`` until the layout it returns is :func:`workable`.

    ``draw`` lays out one candidate from the task's generator (so the sequence of candidates,
    and the accepted one, is a function of the generator's state) and lists its world-frame
    work points under ``info["work_points"]`` (and options under ``info["work_options"]``).
    The returned layout's ``info[LAYOUT_DRAWS]`` is the number of candidates drawn (1 when the
    first was kept).

    Raises:
        InvalidInputError: no candidate was workable in ``max_resamples`` draws.
    """
    for draws in range(1, max_resamples + 1):
        layout = draw()
        if workable(layout):
            return replace(layout, info={**layout.info, LAYOUT_DRAWS: draws})
    raise InvalidInputError(
        f"Task {task_name!r} found no layout whose work points the arm reaches in "
        f"{max_resamples} draws; its boundaries lie outside the arm's reach "
        f"({DEFAULT_WORKSPACE.describe()} pointing down, further with the tool tilted)."
    )
