"""The reachability rule of every layout: resample until the arm can work every needed point.

As RLBench resets and resamples an episode whose waypoints the robot cannot reach, a task here
lists the **work points** of a layout (world frame, metres): where the tool centre point must
go, pointing down, to solve the episode (a grasp point and the column above it, a button's cap,
the point above a bin, ...). A layout is accepted only when every work point, converted to the
robot base frame (``world - scene.ROBOT_BASE_POS``; the base axes are the world's), lies inside
the arm's workspace (``hammr.sim.workspace.DEFAULT_WORKSPACE``) shrunk by ``REACH_MARGIN``;
otherwise the task draws a new layout from the same generator. Distractors need no work points.

Everything here is pure: the accepted layout is a function of the generator's state.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError
from hammr.sim.scene import ROBOT_BASE_POS
from hammr.sim.tasks.base import Layout
from hammr.sim.workspace import DEFAULT_WORKSPACE, Workspace

__all__ = [
    "REACH_MARGIN",
    "WORK_COLUMN",
    "column",
    "reachable",
    "sample_reachable",
    "to_base",
    "unreachable_points",
    "work_points",
    "working_space",
]

REACH_MARGIN = 0.01
"""How far inside the workspace's horizontal and spherical bounds a work point must lie, m."""
WORK_COLUMN = 0.20
"""Height of the column above a grasp or press point that the tool must be able to work in
(its approach and lift), metres."""
_COLUMN_STEP = 0.025
MAX_RESAMPLES = 2000
"""Layouts drawn before a task gives up (a task whose boundaries lie out of reach)."""


def working_space(margin: float = REACH_MARGIN) -> Workspace:
    """``DEFAULT_WORKSPACE`` shrunk by ``margin`` m: the x, y box and the reach sphere inwards,
    the inner sphere outwards (the z bounds are kept; the table decides how low a tool goes)."""
    ws = DEFAULT_WORKSPACE
    shrink = np.array([margin, margin, 0.0])
    low = np.asarray(ws.min + shrink, dtype=float)
    high = np.asarray(ws.max - shrink, dtype=float)
    return replace(
        ws,
        min=low,
        max=high,
        inner_radius=ws.inner_radius + margin,
        reach_radius=ws.reach_radius - margin,
    )


_WORKING_SPACE = working_space()


def to_base(point: Sequence[float]) -> NDArray[np.float64]:
    """Robot base-frame position of the world point ``point`` (metres)."""
    return np.asarray(point, dtype=float) - np.asarray(ROBOT_BASE_POS, dtype=float)


def column(point: Sequence[float], height: float = WORK_COLUMN) -> list[tuple[float, float, float]]:
    """World points from ``point`` straight up to ``height`` m above it, every 2.5 cm."""
    x, y, z = (float(v) for v in point)
    steps = max(1, int(np.ceil(height / _COLUMN_STEP - 1e-9)))
    return [(x, y, z + height * i / steps) for i in range(steps + 1)]


def unreachable_points(
    points: Iterable[Sequence[float]], workspace: Workspace = _WORKING_SPACE
) -> list[tuple[float, float, float]]:
    """The world points among ``points`` whose base-frame positions lie outside ``workspace``."""
    out = []
    for p in points:
        if not workspace.contains(to_base(p)):
            out.append((float(p[0]), float(p[1]), float(p[2])))
    return out


def reachable(points: Iterable[Sequence[float]], workspace: Workspace = _WORKING_SPACE) -> bool:
    """Whether every world point of ``points`` lies inside ``workspace`` (base frame)."""
    return not unreachable_points(points, workspace)


def work_points(layout: Layout) -> tuple[tuple[float, float, float], ...]:
    """The world-frame work points a layout lists under ``info["work_points"]``."""
    points = layout.info.get("work_points", ())
    return tuple((float(p[0]), float(p[1]), float(p[2])) for p in points)  # type: ignore[attr-defined]


def sample_reachable(
    task_name: str, draw: Callable[[], Layout], *, max_resamples: int = MAX_RESAMPLES
) -> Layout:
    """Call ``draw`` until the layout it returns has all its work points reachable.

    ``draw`` lays out one candidate from the task's generator (so the sequence of candidates,
    and the accepted one, is a function of the generator's state) and lists its world-frame
    work points under ``info["work_points"]``.

    Raises:
        InvalidInputError: no candidate was reachable in ``max_resamples`` draws.
    """
    for _ in range(max_resamples):
        layout = draw()
        if reachable(work_points(layout)):
            return layout
    raise InvalidInputError(
        f"Task {task_name!r} found no layout whose work points the arm reaches in "
        f"{max_resamples} draws; its boundaries lie outside the workspace "
        f"({DEFAULT_WORKSPACE.describe()})."
    )
