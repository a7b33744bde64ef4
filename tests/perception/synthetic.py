"""A tiny ray caster for perception tests: scenes hammr's simulator never renders.

Boxes, spheres and horizontal rectangles in the robot base frame (metres), a pinhole camera
looking at a point, one directional light of any colour plus ambient. It returns protocol
Observations (RGB, depth along the optical axis, base-frame points, K with pixel centres at
integers, T_base_camera in OpenCV axes) and, when asked, the robot mask of the parts flagged
as the robot. Written for tests only: slow-ish (pure numpy), exact depth.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class Box:
    centre: Vec
    size: Vec
    color: Vec
    yaw: float = 0.0
    robot: bool = False


@dataclass(frozen=True)
class Sphere:
    centre: Vec
    radius: float
    color: Vec
    robot: bool = False


@dataclass(frozen=True)
class Rect:
    """A horizontal rectangle at height ``z`` (x0, x1, y0, y1), facing up."""

    z: float
    extent: tuple[float, float, float, float]
    color: Vec
    robot: bool = False


@dataclass(frozen=True)
class Light:
    direction: Vec = (0.3, 0.2, -1.0)  # towards which the light travels
    color: Vec = (1.0, 1.0, 1.0)
    diffuse: float = 0.6
    ambient: float = 0.3


@dataclass(frozen=True)
class Camera:
    name: str
    position: Vec
    target: Vec
    fovy_deg: float = 45.0
    width: int = 320
    height: int = 240


@dataclass
class Scene:
    parts: list[Box | Sphere | Rect] = field(default_factory=list)
    light: Light = field(default_factory=Light)


def _pose(cam: Camera) -> NDArray[np.float64]:
    p = np.asarray(cam.position, float)
    f = np.asarray(cam.target, float) - p
    f /= np.linalg.norm(f)
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(f, right)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = right, down, f, p
    return T


def _hit_box(o: NDArray, d: NDArray, b: Box) -> tuple[NDArray, NDArray]:
    c, s = np.cos(b.yaw), np.sin(b.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    ol = (o - np.asarray(b.centre)) @ R
    dl = d @ R
    half = np.asarray(b.size) / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - ol) / dl
        t2 = (half - ol) / dl
    tmin = np.minimum(t1, t2)
    tmax = np.maximum(t1, t2)
    tn = np.nanmax(tmin, axis=1)
    tf = np.nanmin(tmax, axis=1)
    t = np.where((tn <= tf) & (tn > 0), tn, np.inf)
    axis = np.nanargmax(tmin, axis=1)
    n_local = np.zeros_like(d)
    rows = np.arange(d.shape[0])
    n_local[rows, axis] = -np.sign(dl[rows, axis])
    return t, n_local @ R.T


def _hit_sphere(o: NDArray, d: NDArray, sp: Sphere) -> tuple[NDArray, NDArray]:
    oc = o - np.asarray(sp.centre)
    b = np.sum(d * oc, axis=1)
    c = np.sum(oc * oc, axis=1) - sp.radius**2
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    t = np.where((disc >= 0) & (t > 0), t, np.inf)
    p = o + d * np.where(np.isfinite(t), t, 0.0)[:, None]
    return t, (p - np.asarray(sp.centre)) / sp.radius


def _hit_rect(o: NDArray, d: NDArray, r: Rect) -> tuple[NDArray, NDArray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (r.z - o[:, 2]) / d[:, 2]
    p = o + d * np.where(np.isfinite(t), t, 0.0)[:, None]
    x0, x1, y0, y1 = r.extent
    inside = (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
    t = np.where(inside & (t > 0) & (d[:, 2] < 0), t, np.inf)
    n = np.zeros_like(d)
    n[:, 2] = 1.0
    return t, n


def render(scene: Scene, cam: Camera, *, mask: bool = True) -> Observation:
    """One camera frame of ``scene``: an Observation with the robot mask (unless ``mask``)."""
    w, h = cam.width, cam.height
    f = 0.5 * h / np.tan(np.radians(cam.fovy_deg) / 2.0)
    K = np.array([[f, 0.0, (w - 1) / 2.0], [0.0, f, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
    T = _pose(cam)
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    rays_c = np.stack([(u - K[0, 2]) / f, (v - K[1, 2]) / f, np.ones_like(u)], axis=-1)
    rays_c = rays_c.reshape(-1, 3)
    d = rays_c @ T[:3, :3].T
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(T[:3, 3], d.shape)
    best_t = np.full(d.shape[0], np.inf)
    normal = np.zeros_like(d)
    color = np.zeros_like(d)
    robot = np.zeros(d.shape[0], dtype=bool)
    for part in scene.parts:
        if isinstance(part, Box):
            t, n = _hit_box(o, d, part)
        elif isinstance(part, Sphere):
            t, n = _hit_sphere(o, d, part)
        else:
            t, n = _hit_rect(o, d, part)
        closer = t < best_t
        best_t[closer] = t[closer]
        normal[closer] = n[closer]
        color[closer] = part.color
        robot[closer] = part.robot
    hit = np.isfinite(best_t)
    light = scene.light
    ldir = -np.asarray(light.direction, float)
    ldir /= np.linalg.norm(ldir)
    shade = light.ambient + light.diffuse * np.clip(normal @ ldir, 0.0, None)
    rgb = np.clip(color * np.asarray(light.color) * shade[:, None], 0.0, 1.0)
    rgb[~hit] = 0.0
    t_hit = np.where(hit, best_t, 0.0)
    p = o + d * t_hit[:, None]
    depth = np.where(hit, (t_hit[:, None] * d) @ T[:3, 2], 0.0)
    points = np.where(hit[:, None], p, np.nan)
    return Observation(
        camera=cam.name,
        rgb=np.round(rgb * 255.0).astype(np.uint8).reshape(h, w, 3),
        depth=depth.astype(np.float32).reshape(h, w),
        points=points.astype(np.float32).reshape(h, w, 3),
        intrinsics=K,
        T_base_camera=T,
        robot_mask=robot.reshape(h, w) if mask else None,
    )


TABLE = Rect(0.0, (-0.2, 1.0, -0.6, 0.6), (0.55, 0.5, 0.45))
FLOOR = Rect(-0.8, (-5.0, 5.0, -5.0, 5.0), (0.35, 0.37, 0.4))
FRONT = Camera("front", (1.3, 0.0, 0.65), (0.45, 0.0, 0.05), fovy_deg=45.0)
ABOVE = Camera("above", (0.45, 0.0, 1.0), (0.45001, 0.0, 0.0), fovy_deg=50.0)
