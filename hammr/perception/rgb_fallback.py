"""Objects seen in colour but absent from depth: their position from the colour images alone.

Some renderers leave translucent geoms (target markers) out of the depth image: the marker's
pixels then carry the depth of whatever lies behind it, or none. The depth path finds no
object there; this module looks for it in colour and places it by geometry alone. Base frame,
metres; pixels with centres at integer coordinates.

1. **Regions by colour.** Each frame is split into regions of smoothly varying colour (CIELAB
   differences between neighbours under a small threshold, after a blur against sensor noise);
   the robot's own pixels are left out. A round kind (sphere, zone) needs a round region (its
   area close to that of its enclosing circle); a colour word is matched relative to the
   frame's regions under the frame's fitted light.
2. **Absent from depth, judged from the data.** A region counts as having no depth of its own
   when most of its pixels have no valid depth, or when its depth runs on smoothly into its
   surroundings across most of its outline (an object with depth of its own stands out of what
   lies behind it), or when its points lie on the support plane. Later (step 4) the position
   found must lie clearly in front of the depth measured at its pixels.
3. **Positions.** A round region's outline is a cone of rays tangent to the object
   (:func:`~hammr.perception.triangulate.silhouette_cone`); its axis is the ray through the
   centre. Regions of one object in two or more cameras are matched by how closely their rays
   meet, and the centre is their intersection (``source="rgb-triangulated"``); the apparent
   sizes then give the radius. With one camera only, the radius of the task's nominal
   description (``TaskInfo.objects``, never a constant here) gives the range
   (``source="rgb-size"``); with neither, there is no position (nothing is guessed).
4. **Checks.** The centre lies above the support plane and in front of the depth measured at
   the region's pixels (the depth shows what is behind the object, not the object).

These positions are less certain than those from depth (an rgb-size range scales with the
object's true size): :attr:`RgbLocated.source` says which way each was found, and the result's
confidence is capped below depth-based ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.backend import ObjectDescription, Observation
from hammr.errors import InvalidInputError
from hammr.perception.colors import estimate_lighting, match_color, region_lab
from hammr.perception.plane import SupportPlane
from hammr.perception.segment import label_regions
from hammr.perception.triangulate import (
    Ray,
    SilhouetteCone,
    TriangulationError,
    intersect_rays,
    silhouette_cone,
)

__all__ = [
    "RGB_CONFIDENCE_CAP",
    "ROUND_MARKER_KINDS",
    "RgbLocated",
    "RgbRegion",
    "color_regions",
    "depth_is_own",
    "edge_strength",
    "locate_from_rgb",
]

FloatArray = NDArray[np.float64]
Source = Literal["rgb-triangulated", "rgb-size"]

RGB_CONFIDENCE_CAP = 0.5
"""Highest confidence an rgb-only position gets (depth-based ones run up to 1)."""

ROUND_MARKER_KINDS: frozenset[str] = frozenset({"sphere", "zone"})
"""The kinds located from colour alone: round markers (their outline fixes their centre)."""
_EDGE_DELTA_E = 3.0  # CIELAB difference across two pixels that parts two regions
_L_WEIGHT = 0.5
_CHROMA = 15.0  # a colour this saturated keeps its hue under shading
_SAME_HUE = float(np.cos(np.radians(20.0)))
_MIN_PIXELS = 25
_MAX_FRACTION = 0.25  # of the image: a larger region is background, not an object
_MIN_ROUNDNESS = 0.7  # region area / enclosing-circle area for a round kind
_OWN_JUMP_FRACTION = 0.5  # of the outline stepping out of the background: depth of its own


@dataclass(frozen=True, eq=False)
class RgbRegion:
    """One region of smoothly varying colour in one frame.

    Attributes:
        camera: the frame's camera.
        mask: ``(H, W)`` bool pixels.
        lab: CIELAB of its brightest pixels.
        roundness: area over the area of its enclosing circle (1 for a disc).
        pixels: how many pixels.
    """

    camera: str
    mask: NDArray[np.bool_]
    lab: FloatArray
    roundness: float
    pixels: int


@dataclass(frozen=True, eq=False)
class RgbLocated:
    """An object placed from colour images alone (base frame, metres).

    Attributes:
        position: ``(3,)`` centre.
        diameter: measured (triangulated) or nominal (rgb-size) diameter.
        source: ``"rgb-triangulated"`` (two or more cameras) or ``"rgb-size"`` (one camera
            and the nominal size).
        cameras: the cameras whose regions were used.
        residual: how far apart the cameras' centre rays pass (m); 0 for one camera.
        confidence: in ``[0, RGB_CONFIDENCE_CAP]``.
        color: the colour asked for when it was matched, else ``None``.
    """

    position: FloatArray
    diameter: float
    source: Source
    cameras: tuple[str, ...]
    residual: float
    confidence: float
    color: str | None


def _lab_image(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    smooth = cv2.GaussianBlur(rgb, (5, 5), 1.0)
    return np.asarray(
        cv2.cvtColor(smooth.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB), dtype=np.float32
    )


def edge_strength(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """``(H, W)`` magnitude of the colour gradient (CIELAB per pixel, L* weighted as for
    regions) of the blurred image: where an outline is sharpest."""
    lab = _lab_image(rgb) * np.array([_L_WEIGHT, 1.0, 1.0], dtype=np.float32)
    gx = cv2.Sobel(lab, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(lab, cv2.CV_32F, 0, 1, ksize=3)
    return np.asarray(np.sqrt((gx * gx + gy * gy).sum(axis=2)), dtype=np.float32)


def _parts(p: NDArray[np.float32], q: NDArray[np.float32]) -> NDArray[np.bool_]:
    """Whether colours ``p`` and ``q`` (CIELAB, ``(..., 3)``) belong to different regions."""
    wl = np.array([_L_WEIGHT, 1.0, 1.0], dtype=np.float32)
    far = np.sqrt((((p - q) * wl) ** 2).sum(axis=-1)) > _EDGE_DELTA_E
    cp = np.hypot(p[..., 1], p[..., 2])
    cq = np.hypot(q[..., 1], q[..., 2])
    dot = p[..., 1] * q[..., 1] + p[..., 2] * q[..., 2]
    same_hue = (cp > _CHROMA) & (cq > _CHROMA) & (dot > _SAME_HUE * cp * cq)
    return np.asarray(far & ~same_hue)


def _roundness(mask: NDArray[np.bool_]) -> float:
    ys, xs = np.nonzero(mask)
    pts = np.column_stack([xs, ys]).astype(np.float32)
    (_, _), r = cv2.minEnclosingCircle(pts)
    return float(mask.sum()) / max(np.pi * (r + 0.5) ** 2, 1.0)


def color_regions(
    observation: Observation,
    *,
    exclude: NDArray[np.bool_] | None = None,
    min_pixels: int = _MIN_PIXELS,
) -> list[RgbRegion]:
    """Regions of smoothly varying colour in a frame (step 1 of the module docstring).

    ``exclude`` marks pixels to leave out (the robot). Regions larger than a quarter of the
    image are background and dropped.
    """
    lab = _lab_image(observation.rgb)
    h, w = lab.shape[:2]
    # central differences (a step spread over a few pixels by the blur counts whole); shading
    # moves lightness most, so L* weighs half, and between two strongly coloured pixels of one
    # hue (the lit and the shaded side of one object) there is no edge
    edge = np.zeros((h, w), dtype=bool)
    edge[:, 1:-1] |= _parts(lab[:, 2:], lab[:, :-2])
    edge[1:-1] |= _parts(lab[2:], lab[:-2])
    keep = ~edge
    if exclude is not None:
        keep &= ~exclude
    labels, kept = label_regions(keep, min_pixels=min_pixels)
    out: list[RgbRegion] = []
    for lab_id, box in kept:
        x0, y0, x1, y1 = box
        crop = labels[y0:y1, x0:x1] == lab_id
        n = int(crop.sum())
        if n > _MAX_FRACTION * h * w:
            continue
        # the edge band belongs half to each side: grow into it by colour
        mask = _grow(lab, labels == lab_id, edge)
        out.append(
            RgbRegion(
                camera=observation.camera,
                mask=mask,
                lab=region_lab(observation.rgb, mask),
                roundness=_roundness(mask),
                pixels=int(mask.sum()),
            )
        )
    return out


def _grow(
    lab: NDArray[np.float32], core: NDArray[np.bool_], edge: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """``core`` plus the edge pixels around it whose colour is nearer the region's colour
    nearby than that of what lies just outside nearby (the outline at the middle of the
    colour transition)."""
    ys, xs = np.nonzero(core)
    h, w = core.shape
    y0, y1 = max(0, ys.min() - 8), min(h, ys.max() + 9)
    x0, x1 = max(0, xs.min() - 8), min(w, xs.max() + 9)
    c = core[y0:y1, x0:x1]
    e = edge[y0:y1, x0:x1]
    lab_c = lab[y0:y1, x0:x1]
    kernel = np.ones((3, 3), np.uint8)
    c8 = c.astype(np.uint8)
    near = cv2.dilate(c8, kernel, iterations=3) > 0
    band = near & e & ~c
    ring = (cv2.dilate(c8, kernel, iterations=6) > 0) & ~near
    if not ring.any() or not band.any():
        return core

    def local(sel: NDArray[np.bool_]) -> NDArray[np.float32]:
        wgt = cv2.blur(sel.astype(np.float32), (9, 9))
        tot = cv2.blur(lab_c * sel[..., None].astype(np.float32), (9, 9))
        return np.asarray(tot / np.maximum(wgt, 1e-6)[..., None], dtype=np.float32)

    d_in = np.linalg.norm((lab_c - local(c))[band], axis=1)
    d_out = np.linalg.norm((lab_c - local(ring))[band], axis=1)
    grown = core.copy()
    sub = grown[y0:y1, x0:x1]
    sub[band] = d_in < d_out
    return grown


def depth_is_own(
    observation: Observation,
    mask: NDArray[np.bool_],
    plane: SupportPlane | None = None,
    *,
    exclude: NDArray[np.bool_] | None = None,
) -> bool:
    """Whether the depth at a region's pixels is the region's own (step 2 of the module docs).

    False when most of its pixels have no valid depth, when its points lie on ``plane``, or
    when its depth runs on into the depth just outside it over most of its outline (pixels in
    ``exclude``, the robot, do not count as outside).
    """
    depth = np.asarray(observation.depth, dtype=np.float64)
    valid = mask & (depth > 0.0) & np.isfinite(depth)
    if valid.sum() < 0.5 * mask.sum():
        return False
    if plane is not None:
        with np.errstate(invalid="ignore"):
            h = plane.height(observation.points[valid])
        thr = max(0.004, 3.0 * plane.noise)
        if np.mean(np.abs(h) < thr) > 0.8:
            return False
    kernel = np.ones((3, 3), np.uint8)
    m8 = mask.astype(np.uint8)
    inner = mask & ~(cv2.erode(m8, kernel, iterations=2) > 0)
    outer = (cv2.dilate(m8, kernel, iterations=3) > 0) & ~(cv2.dilate(m8, kernel) > 0)
    outer &= (depth > 0.0) & np.isfinite(depth)
    if exclude is not None:
        outer &= ~exclude
    ys, xs = np.nonzero(inner & valid)
    if ys.size == 0 or not outer.any():
        return True  # nothing to compare it with: do not claim it is absent
    # each inner outline pixel against the nearest outside pixel with a depth
    dist, labels = cv2.distanceTransformWithLabels(
        (~outer).astype(np.uint8), cv2.DIST_L2, 3, labelType=cv2.DIST_LABEL_PIXEL
    )
    idx = np.asarray(labels, dtype=np.int64)
    oy, ox = np.nonzero(outer)
    lut = np.zeros(int(idx.max()) + 1, dtype=np.int64)
    lut[idx[oy, ox]] = np.arange(oy.size)
    near = lut[idx[ys, xs]]
    d_in = depth[ys, xs]
    d_out = depth[oy[near], ox[near]]
    close = dist[ys, xs] <= 6.0
    if close.sum() < 8:
        return True
    tol = np.maximum(0.01, 0.02 * d_in[close])
    steps = (d_out[close] - d_in[close]) > tol
    return bool(np.mean(steps) >= _OWN_JUMP_FRACTION)


@dataclass
class _View:
    obs: Observation
    region: RgbRegion
    cone: SilhouetteCone

    @property
    def ray(self) -> Ray:
        return self.cone.axis


def _candidates(
    obs: Observation,
    plane: SupportPlane | None,
    robot: NDArray[np.bool_] | None,
    color: str | None,
) -> list[_View]:
    regions = color_regions(obs, exclude=robot)
    if not regions:
        return []
    grad = edge_strength(obs.rgb)
    shaped = [r for r in regions if r.roundness >= _MIN_ROUNDNESS]
    if color is not None and shaped:
        light = estimate_lighting([r.lab for r in regions])
        picked = [shaped[i] for i, _ in match_color(color, [r.lab for r in shaped], lighting=light)]
    else:
        picked = shaped
    views = []
    for r in picked:
        if depth_is_own(obs, r.mask, plane, exclude=robot):
            continue
        try:
            cone = silhouette_cone(
                r.mask, obs.intrinsics, obs.T_base_camera, occluded=robot, edge_strength=grad
            )
        except TriangulationError:
            continue
        if cone.rms > 0.15 * cone.half_angle:
            continue  # no circle: not the silhouette of a round object
        views.append(_View(obs, r, cone))
    return views


def _radius_seen(view: _View, point: FloatArray) -> float:
    return float(np.linalg.norm(point - view.ray.origin) * np.sin(view.cone.half_angle))


def _in_front_of_depth(view: _View, point: FloatArray, radius: float) -> bool:
    """The measured depth at the region lies behind the object's front (it shows what is
    behind), or is missing."""
    obs = view.obs
    depth = obs.depth[view.region.mask]
    depth = depth[(depth > 0.0) & np.isfinite(depth)]
    if depth.size == 0:
        return True
    T = np.asarray(obs.T_base_camera, dtype=np.float64)
    z = float((T[:3, :3].T @ (point - T[:3, 3]))[2])
    return bool(np.median(depth) > z - radius + max(0.01, radius))


def _nominal_radius(kind: str | None, objects: Sequence[ObjectDescription]) -> float | None:
    for d in objects:
        if d.size is not None and kind is not None and d.kind == kind:
            return float(max(d.size)) / 2.0
    return None


def locate_from_rgb(
    frames: Sequence[tuple[Observation, SupportPlane | None, NDArray[np.bool_] | None]],
    kind: str | None,
    color: str | None,
    objects: Sequence[ObjectDescription] = (),
) -> list[RgbLocated]:
    """Objects of ``kind`` (and ``color``) seen in colour but absent from depth, best first.

    ``frames`` are ``(observation, support plane or None, robot pixels or None)``; ``objects``
    the task's nominal descriptions (the radius for a one-camera range). Only round kinds
    (:data:`ROUND_MARKER_KINDS`: spheres and zones, the markers renderers leave out of depth)
    are located; another kind is :class:`InvalidInputError`. Returns an empty list when no
    such object is seen. Raises :class:`TriangulationError` when one is seen in one camera
    only and the task gives no nominal size.
    """
    if kind not in ROUND_MARKER_KINDS:
        raise InvalidInputError(
            f"Locating from colour alone covers round markers "
            f"({', '.join(sorted(ROUND_MARKER_KINDS))}), not a {kind!r}: its position needs depth."
        )
    per_camera = [_candidates(obs, plane, robot, color) for obs, plane, robot in frames]
    views = [v for vs in per_camera for v in vs]
    if not views:
        return []
    planes = [p for _, p, _ in frames if p is not None]
    nominal = _nominal_radius(kind, objects)
    found: list[RgbLocated] = []
    used: set[int] = set()
    order = sorted(range(len(views)), key=lambda i: -views[i].region.pixels)
    for i in order:
        if i in used:
            continue
        group = [i]
        for j in order:
            if (
                j in used
                or j in group
                or any(views[j].obs.camera == views[g].obs.camera for g in group)
            ):
                continue
            try:
                p, res = intersect_rays([views[g].ray for g in (*group, j)])
            except TriangulationError:
                continue
            scale = _scale(views, [*group, j], p, nominal)
            if res <= max(0.005, 0.25 * scale):
                group.append(j)
        located = _place(views, group, nominal, planes, color)
        if located is None and len(group) > 1:  # a wrong match: the view on its own
            group = [i]
            located = _place(views, group, nominal, planes, color)
        if located is not None:
            found.append(located)
            used.update(group)
    if not found and nominal is None:
        raise TriangulationError(
            f"A {kind} shows in colour with no depth of its own in one camera only, and the "
            "task gives no nominal size: its range cannot be told. Add a camera or describe the "
            "object's size in TaskInfo.objects."
        )
    found.sort(key=lambda o: (o.source != "rgb-triangulated", -o.confidence))
    return found


def _scale(views: list[_View], group: list[int], point: FloatArray, nominal: float | None) -> float:
    return float(np.median([_radius_seen(views[g], point) for g in group]))


def _place(
    views: list[_View],
    group: list[int],
    nominal: float | None,
    planes: list[SupportPlane],
    color: str | None,
) -> RgbLocated | None:
    members = [views[g] for g in group]
    source: Source
    if len(members) >= 2:
        point, residual = intersect_rays([m.ray for m in members])
        radius = _scale(views, group, point, nominal)
        source = "rgb-triangulated"
    else:
        m = members[0]
        if nominal is None:
            return None
        point, residual, radius = m.cone.centre(nominal), 0.0, nominal
        source = "rgb-size"
    if nominal is not None and not 0.6 * nominal <= radius <= 1.6 * nominal:
        return None  # another object: its size is not the described one
    if planes and min(p.height(point) for p in planes) < -0.01:
        return None  # below the support surface
    if not all(_in_front_of_depth(m, point, radius) for m in members):
        return None  # the depth shows this object after all: not a marker left out of depth
    roundness = float(np.mean([m.region.roundness for m in members]))
    agree = 1.0 if source == "rgb-triangulated" else 0.7
    conf = float(np.clip(RGB_CONFIDENCE_CAP * min(roundness, 1.0) * agree, 0.0, RGB_CONFIDENCE_CAP))
    return RgbLocated(
        position=np.asarray(point, dtype=np.float64),
        diameter=2.0 * radius,
        source=source,
        cameras=tuple(sorted({m.obs.camera for m in members})),
        residual=float(residual),
        confidence=conf,
        color=color,
    )
