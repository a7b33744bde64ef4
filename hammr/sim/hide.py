"""Render the simulated scene with a geom hidden: how a renderer that leaves a geom out shows it.

Another simulator's renderer leaves translucent geoms out of its depth image; the evaluation
reproduces that by rendering a frame twice, with a marker and without it (see
:mod:`hammr.benchmarks.absent_depth`). MuJoCo draws no geom whose colour has alpha 0, in colour
or depth, so hiding is setting that alpha and restoring it afterwards. Nothing moves and the
physics is untouched (alpha is a visual property only).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import mujoco

from hammr.errors import InvalidInputError

__all__ = ["hidden_geom"]


@contextmanager
def hidden_geom(model: mujoco.MjModel, geom: str) -> Iterator[None]:
    """Within the block, geom ``geom`` of ``model`` is drawn by no camera.

    Raises :class:`InvalidInputError` for a geom the model lacks.
    """
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
    if gid < 0:
        raise InvalidInputError(f"The scene has no geom named {geom!r}.")
    rgba = model.geom_rgba[gid].copy()
    model.geom_rgba[gid, 3] = 0.0
    try:
        yield
    finally:
        model.geom_rgba[gid] = rgba
