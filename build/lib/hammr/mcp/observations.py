"""ObservationStore: camera arrays a client can fetch after ``get_camera_observation``.

A tool result carries the colour image as MCP image content and a summary of depth and the
point cloud; the full arrays (``rgb``, ``depth`` in metres, ``points`` in the base frame,
``intrinsics``, ``T_base_camera``, ``robot_mask`` where known) are saved as one ``.npz`` file in
the server's folder and served as the MCP resource ``hammr://observations/{id}``. The newest
``keep`` observations are kept; older files are deleted.

The protocol defines the point cloud by the depth, the intrinsics and the camera pose, so where
the backend's points agree with that to within :data:`POINTS_TOLERANCE` (checked on every
frame) the file leaves them out and :func:`load_arrays` computes them again; points that
disagree (a backend with a separate point source) are sent as they are.
"""

from __future__ import annotations

import io
import secrets
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.errors import InvalidInputError
from hammr.perception.geometry import depth_to_points_camera

__all__ = ["POINTS_TOLERANCE", "ObservationStore", "load_arrays", "summarize"]

URI_PREFIX = "hammr://observations/"

POINTS_TOLERANCE = 1e-5
"""Largest difference (m) between a backend's points and the recomputed ones for the points
to be left out of the file."""


class ObservationStore:
    """The newest ``keep`` observations' arrays, as files in ``folder``."""

    def __init__(self, folder: Path, keep: int = 8) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._keep = keep
        self._files: OrderedDict[str, Path] = OrderedDict()
        self._lock = threading.Lock()

    def save(self, obs: Observation) -> tuple[str, Path]:
        """Save ``obs``'s arrays; returns its resource URI and its file."""
        key = f"{obs.camera}-{secrets.token_hex(6)}"
        path = self.folder / f"{key}.npz"
        arrays = {
            "rgb": obs.rgb,
            "depth": obs.depth,
            "intrinsics": obs.intrinsics,
            "T_base_camera": obs.T_base_camera,
        }
        if not points_from_depth(obs):
            arrays["points"] = obs.points
        if obs.robot_mask is not None:
            arrays["robot_mask"] = obs.robot_mask
        with path.open("wb") as f:
            np.savez(f, **arrays)  # type: ignore[arg-type]
        with self._lock:
            self._files[key] = path
            while len(self._files) > self._keep:
                _, old = self._files.popitem(last=False)
                old.unlink(missing_ok=True)
        return URI_PREFIX + key, path

    def read(self, key: str) -> bytes:
        """The ``.npz`` bytes of observation ``key``."""
        with self._lock:
            path = self._files.get(key)
        if path is None:
            raise InvalidInputError(
                f"No kept observation {key!r}; only the newest {self._keep} are kept."
            )
        return path.read_bytes()


def load_arrays(blob: bytes, camera: str) -> Observation:
    """An Observation from a store's ``.npz`` bytes (points recomputed where left out)."""
    with np.load(io.BytesIO(blob)) as f:
        depth, K, T = f["depth"], f["intrinsics"], f["T_base_camera"]
        points = f["points"] if "points" in f.files else derived_points(depth, K, T)
        return Observation(
            camera=camera,
            rgb=f["rgb"],
            depth=depth,
            points=points,
            intrinsics=K,
            T_base_camera=T,
            robot_mask=f["robot_mask"] if "robot_mask" in f.files else None,
        )


def derived_points(
    depth: NDArray[np.float32], K: NDArray[np.float64], T_base_camera: NDArray[np.float64]
) -> NDArray[np.float32]:
    """``(H, W, 3)`` base-frame points of ``depth`` (m; NaN where depth is 0), as the protocol
    defines them: ``p_base = T_base_camera @ [d * K^-1 [u, v, 1], 1]``."""
    T = np.asarray(T_base_camera, dtype=np.float64)
    rays = _rays(np.asarray(K, dtype=np.float64), T[:3, :3], *depth.shape)
    d = np.where(depth > 0.0, depth, np.float32(np.nan))
    p_base = rays * d[..., None]
    p_base += T[:3, 3].astype(np.float32)
    return p_base


def points_from_depth(obs: Observation) -> bool:
    """Whether ``obs.points`` are its depth's points (NaN alike, within the tolerance)."""
    derived = derived_points(obs.depth, obs.intrinsics, obs.T_base_camera)
    if derived.shape != obs.points.shape:
        return False
    with np.errstate(invalid="ignore"):
        off = ~(np.abs(derived - obs.points) <= POINTS_TOLERANCE)  # NaN counts as off
    # Off only where both are NaN (no depth there).
    return bool(np.isnan(derived[off]).all() and np.isnan(obs.points[off]).all())


_RAYS: OrderedDict[tuple[bytes, bytes, int, int], NDArray[np.float32]] = OrderedDict()


def _rays(K: NDArray[np.float64], R: NDArray[np.float64], h: int, w: int) -> NDArray[np.float32]:
    """``(H, W, 3)`` rays through every pixel centre, unit depth, rotated into the base frame
    by ``R`` (cached for the few fixed cameras a robot has)."""
    key = (K.tobytes(), R.tobytes(), h, w)
    rays = _RAYS.get(key)
    if rays is None:
        rays = (depth_to_points_camera(np.ones((h, w)), K) @ R.T).astype(np.float32)
        _RAYS[key] = rays
        while len(_RAYS) > 8:
            _RAYS.popitem(last=False)
    return rays


_SUMMARY_STRIDE = 4


def summarize(obs: Observation) -> dict[str, object]:
    """What a person or a model reads of the depth and the point cloud (m, base frame): the
    valid fraction of all pixels; depth and point ranges over every 4th pixel each way."""
    valid = obs.valid
    count = int(valid.sum())
    step = _SUMMARY_STRIDE
    sub = valid[::step, ::step]
    out: dict[str, object] = {
        "camera": obs.camera,
        "width": obs.width,
        "height": obs.height,
        "intrinsics": obs.intrinsics.tolist(),
        "T_base_camera": obs.T_base_camera.tolist(),
        "valid_depth_fraction": round(count / max(1, valid.size), 4),
    }
    if sub.any():
        d = obs.depth[::step, ::step][sub]
        pts = obs.points[::step, ::step][sub]
        out["depth_m"] = {
            "min": round(float(d.min()), 4),
            "median": round(float(np.median(d)), 4),
            "max": round(float(d.max()), 4),
        }
        out["points_base_m"] = {
            "count": count,
            "min": np.round(np.nanmin(pts, axis=0), 4).tolist(),
            "max": np.round(np.nanmax(pts, axis=0), 4).tolist(),
        }
    return out
