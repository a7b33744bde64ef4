"""The default robot: a simulated Franka-Panda-like arm in MuJoCo, driven by mink IK.

Only this package imports ``mujoco`` and ``mink``. Rendering runs headless: ``MUJOCO_GL``
defaults to ``egl`` (set before MuJoCo is first imported).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hammr.sim.backend import GroundTruth, MujocoBackend, ObjectTruth

__all__ = ["GroundTruth", "MujocoBackend", "ObjectTruth"]


def __getattr__(name: str) -> Any:
    # Lazy, so that ``hammr.sim.scene`` and the tasks import without loading the backend.
    if name in __all__:
        from hammr.sim import backend

        return getattr(backend, name)
    raise AttributeError(f"module 'hammr.sim' has no attribute {name!r}")
