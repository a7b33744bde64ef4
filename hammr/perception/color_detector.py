"""The embedded default detector: 3D regions above the support plane, kinds by fitted form.

No weights, no network, and no sizes, colours or lights of any particular world. Steps, per
camera frame (base frame, metres):

1. the support plane (:func:`~hammr.perception.plane.fit_support_plane`: RANSAC over the
   workspace region, so a floor far below or a wall does not count) and the depth noise it
   shows; the robot's own pixels are removed (:mod:`hammr.perception.selfmask`);
2. object pixels stand clear of the plane by more than the noise allows (flat targets, which
   do not, differ from the plane by colour); they are split into regions wherever neighbouring
   points jump in depth and wherever the hue turns or colour meets grey (so a block against
   the hand, or a block on a block of another colour, parts);
3. each region is described by fitted geometry: its footprint rectangle and fill, its flat
   levels, a least-squares sphere, how much of its inside lies below its rim; and by its
   colour (the median CIELAB of its brightest pixels, the lit top face);
4. each kind is a form, never a size: a box (flat top, rectangular, upright sides), a sphere
   (resting or floating), a button (a smaller cap centred on a broad base), a container (a rim
   with the inside lower), a flat target (a patch on the plane), a round or irregular item.
   Where the task describes its objects (``TaskInfo.objects``, nominal sizes and colours) the
   description must agree too;
5. the frame's light is estimated from the regions' colours and the plane
   (:func:`~hammr.perception.colors.estimate_lighting`), and a phrase's colour word is matched
   against the candidates under that light, relative to the scene; a colour the task does not
   name must also hold under the other lights the frame fits about as well
   (:func:`~hammr.perception.colors.plausible_lightings`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.backend import ObjectDescription, Observation
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.colors import (
    Lighting,
    match_color,
    name_color,
    normalize_color_word,
    plausible_lightings,
    region_lab,
)
from hammr.perception.detector import Detection2D, FrameContext
from hammr.perception.framecache import array_key, memo
from hammr.perception.localize import fit_sphere, footprint
from hammr.perception.localize import mode_height as _mode_z
from hammr.perception.phrases import KINDS, Query, parse_phrase, parse_prompt
from hammr.perception.plane import SupportPlane, fit_support_plane
from hammr.perception.segment import depth_edges, label_regions

__all__ = [
    "ColorDetector",
    "Region",
    "describe_regions",
    "frame_lighting",
    "frame_lightings",
    "hint_for",
    "kind_score",
]

FloatArray = NDArray[np.float64]

_MIN_ABOVE = 0.004  # m: least height above the plane that counts as an object (exact depth)
_TABLE_DELTA_E = 20.0  # colour difference from the plane that marks a flat object
_MAX_POINTS = 1500  # descriptors use at most this many points per region
_MANIPULABLE = 0.8  # m: regions wider or taller than this are no tabletop object
_BASE_CLEARANCE = 0.09  # m: regions centred this close to the base axis are the robot's base
_SCATTER = 2.0  # sigmas of a frame's sideways depth-noise scatter kept off a footprint's edge


def _plane_key(plane: SupportPlane) -> tuple[object, ...]:
    return (plane.normal.tobytes(), plane.offset, plane.noise, plane.area)


def _above_threshold(plane: SupportPlane) -> float:
    return max(_MIN_ABOVE, 3.0 * plane.noise)


@dataclass(frozen=True, eq=False)
class Region:
    """One candidate object in one frame (base frame, metres; heights above the plane).

    Attributes:
        mask: ``(H, W)`` bool pixels of the region.
        box: ``(x0, y0, x1, y1)`` pixel box.
        points: ``(N, 3)`` base-frame points of its pixels.
        lab: CIELAB of its brightest 30 % of pixels (its lit top face).
        lab_low: CIELAB of the pixels on its lower flat level (a button's base), or ``None``.
        height: its top above the plane; ``bottom``: its lowest seen points above the plane.
        sides: footprint sides, longest first; ``fill``: convex-hull area over footprint area.
        top_sides: sides of the footprint of its top face alone.
        radius, sphere_rms: least-squares sphere through its points (``nan`` when unfit).
        centre_height: the fitted sphere's centre above the plane (``nan`` when unfit).
        flat_top: fraction of points within the noise band of the top.
        inside_low: how hollow it is, in [0, 1]: the fraction of the points over the inner
            part of the footprint that lie well below the top, or, where more, how little of
            its top level lies inside its rim (a container seen from low down).
        low_level: height of a second, lower flat level (``nan`` when there is none);
            ``low_flat``: the fraction of points on it; ``upper_sides``: footprint sides of
            what stands above that level.
        plane_z: the plane's base-frame height under the region.
        noise: the frame's depth noise (m).
        elevation: how steeply the camera looks down at it, radians (pi/2: straight down).
        sphere_centre: ``(3,)`` base-frame centre of the fitted sphere (``nan`` when unfit).
        occluded: the share, in [0, 1], of the pixels just outside its outline that are the
            robot's or lie beyond the image: how much of its outline is where something
            else hides it (its seen width may then fall short of its real one).
    """

    mask: NDArray[np.bool_]
    box: tuple[int, int, int, int]
    points: FloatArray
    lab: FloatArray
    lab_low: FloatArray | None
    height: float
    bottom: float
    sides: FloatArray
    fill: float
    top_sides: FloatArray
    radius: float
    sphere_rms: float
    centre_height: float
    flat_top: float
    inside_low: float
    low_level: float
    low_flat: float
    upper_sides: FloatArray
    plane_z: float
    noise: float
    elevation: float = 0.0
    sphere_centre: FloatArray = field(default_factory=lambda: np.full(3, np.nan))
    occluded: float = 0.0


def _plane_lab8(obs: Observation, h: FloatArray, band: float) -> NDArray[np.uint8] | None:
    """OpenCV 8-bit CIELAB of the plane (median of pixels on it), or ``None``."""
    with np.errstate(invalid="ignore"):
        on = np.abs(h[::8, ::8]) < band
    pix = obs.rgb[::8, ::8][on]
    if pix.shape[0] == 0:
        return None
    lab = cv2.cvtColor(pix.reshape(1, -1, 3), cv2.COLOR_RGB2LAB).reshape(-1, 3)
    return np.asarray(np.median(lab, axis=0), dtype=np.uint8)


def plane_lab(obs: Observation, plane: SupportPlane) -> FloatArray | None:
    """CIELAB (L* 0-100) of the support plane's colour in ``obs``, or ``None``."""
    h = plane.height(obs.points[::8, ::8])
    with np.errstate(invalid="ignore"):
        on = np.abs(h) < max(0.003, 2.0 * plane.noise)
    pix = obs.rgb[::8, ::8][on]
    if pix.shape[0] < 10:
        return None
    from hammr.perception.colors import srgb_to_lab

    return np.asarray(np.median(srgb_to_lab(pix), axis=0), dtype=np.float64)


def _flat_mask(obs: Observation, h: FloatArray, band: float) -> NDArray[np.bool_]:
    """Pixels on the plane whose colour differs clearly from the plane's."""
    ref = _plane_lab8(obs, h, max(0.003, band / 3.0))
    if ref is None:
        return np.zeros(h.shape, dtype=bool)
    lab = cv2.cvtColor(obs.rgb, cv2.COLOR_RGB2LAB)
    d = np.asarray(cv2.absdiff(lab, np.full(lab.shape, ref, dtype=np.uint8)), dtype=np.uint8)
    diff = d[..., 0].astype(np.uint16)  # the channels' sum, as adds (a reduce is slow here)
    diff += d[..., 1]
    diff += d[..., 2]
    with np.errstate(invalid="ignore"):
        near = np.abs(h) < band
    return np.asarray(near & (diff > _TABLE_DELTA_E * 1.5))


def _color_edges(rgb: NDArray[np.uint8]) -> NDArray[np.bool_]:
    """Pixels where the hue turns sharply or colour meets grey (shading-insensitive).

    Shading moves lightness, not the direction of (a*, b*); so neighbours part when both are
    coloured (chroma > 15) and their hues differ by more than 35 degrees, or when one is
    coloured and the other nearly grey (chroma < 8).
    """
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB).astype(np.float32)
    a = lab[..., 1] - 128.0
    b = lab[..., 2] - 128.0
    c = np.sqrt(a * a + b * b)
    edges = np.zeros(rgb.shape[:2], dtype=bool)
    cos_lim = np.float32(np.cos(np.radians(35.0)))
    for sl0, sl1 in (
        ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
        ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
    ):
        c0, c1 = c[sl0], c[sl1]
        dot = a[sl0] * a[sl1] + b[sl0] * b[sl1]
        both = (c0 > 15.0) & (c1 > 15.0)
        turn = both & (dot < cos_lim * c0 * c1)
        grey = ((c0 > 20.0) & (c1 < 8.0)) | ((c1 > 20.0) & (c0 < 8.0))
        e = turn | grey
        edges[sl0] |= e
        edges[sl1] |= e
    return edges


def describe_regions(
    observation: Observation,
    *,
    plane: SupportPlane | None = None,
    robot: NDArray[np.bool_] | None = None,
    min_pixels: int = 20,
    flat: bool = True,
) -> list[Region]:
    """Split a frame into candidate object regions (steps 1-3 of the module docstring).

    ``plane`` is fitted when not given; ``robot`` masks the robot's own pixels. ``flat=False``
    skips flat objects (those that stand no higher than the depth noise above the plane and
    differ from it only by colour), which saves a colour pass over the whole image.
    """
    obs = observation
    if obs.points.shape != (*obs.rgb.shape[:2], 3):
        raise InvalidInputError("observation.points must be (H, W, 3) like its image.")
    if robot is not None and robot.shape != obs.rgb.shape[:2]:
        raise InvalidInputError("robot must be an (H, W) mask like the image.")
    pl = plane if plane is not None else fit_support_plane(obs, exclude=robot)
    h = pl.height(obs.points)
    thr = _above_threshold(pl)
    hs = h
    if pl.noise > 0.0015:  # noisy depth: decide "above" on a median-filtered height
        filled = h.astype(np.float32)
        filled[np.isnan(filled)] = -1.0
        hs = cv2.medianBlur(filled, 5).astype(np.float64)
        hs[~np.isfinite(h)] = np.nan
    with np.errstate(invalid="ignore"):
        above = hs > thr
    fg = (above | _flat_mask(obs, h, thr)) if flat else above
    if robot is not None:
        fg &= ~robot
    jump = max(0.01, 4.0 * pl.noise)
    fg &= ~depth_edges(obs.depth, jump)
    rows, cols = np.flatnonzero(fg.any(axis=1)), np.flatnonzero(fg.any(axis=0))
    if rows.size:  # colour edges only where there is foreground
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        fg[r0:r1, c0:c1] &= ~_color_edges(obs.rgb[r0:r1, c0:c1])
    labels, kept = label_regions(fg, min_pixels=min_pixels)
    regions: list[Region] = []
    for lab_id, box in kept:
        x0, y0, x1, y1 = box
        crop = labels[y0:y1, x0:x1] == lab_id
        region = _describe(obs, crop, box, pl, robot)
        if region is not None:
            regions.append(region)
    return regions


def _in_rect(
    xy: FloatArray, centre: FloatArray, sides: FloatArray, yaw: float, k: float
) -> NDArray[np.bool_]:
    c, s = np.cos(yaw), np.sin(yaw)
    d = xy - centre
    u = d[:, 0] * c + d[:, 1] * s
    v = -d[:, 0] * s + d[:, 1] * c
    return np.asarray((np.abs(u) <= k * sides[0] / 2) & (np.abs(v) <= k * sides[1] / 2))


def _describe(
    obs: Observation,
    crop: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    plane: SupportPlane,
    robot: NDArray[np.bool_] | None = None,
) -> Region | None:
    x0, y0, x1, y1 = box
    pts_all = np.asarray(obs.points[y0:y1, x0:x1][crop], dtype=np.float64)
    pts_all = pts_all[np.isfinite(pts_all[:, 2])]
    if pts_all.shape[0] < 10:
        return None
    step = max(1, pts_all.shape[0] // _MAX_POINTS)
    pts = pts_all[::step]
    hz = plane.height(pts)
    band = max(0.004, 2.5 * plane.noise)
    top = float(np.percentile(hz, 99.0))
    bottom = float(np.percentile(hz, 2.0))
    centre, sides, yaw = footprint(pts[:, :2])
    if sides.max() > _MANIPULABLE or top > _MANIPULABLE:
        return None  # no tabletop object: a wall, the robot's arm where no mask removed it
    if float(np.hypot(*np.median(pts[:, :2], axis=0))) < _BASE_CLEARANCE:
        return None  # the robot's own base, standing at the base frame's origin
    hull = cv2.convexHull(np.ascontiguousarray(pts[:, :2] * 1000.0, dtype=np.float32))
    rect_area = float(sides[0] * sides[1]) * 1e6
    fill = float(cv2.contourArea(hull)) / rect_area if rect_area > 0 else 0.0
    top_pts = pts[hz >= top - band]
    top_sides = np.sort(footprint(top_pts[:, :2])[1])[::-1] if top_pts.shape[0] >= 3 else sides
    try:
        sc, radius, rms = fit_sphere(pts)
        centre_h = float(plane.height(sc))
    except Exception:
        sc = np.full(3, np.nan)
        radius, rms, centre_h = float("nan"), float("nan"), float("nan")
    flat_top = float(np.mean(hz > top - band))
    elevation = _elevation(obs, np.median(pts, axis=0))
    # the inner part of the footprint, kept _SCATTER sigmas of the sideways scatter of depth
    # noise inside its edge: seen from low down, the noise moves points of the low side
    # faces into the footprint (and widens it), where they would make a solid block hollow
    scatter = _SCATTER * _sideways_noise(plane.noise, elevation)
    inner = _in_rect(pts[:, :2], centre, np.maximum(0.6 * sides - 2.0 * scatter, 0.0), yaw, 1.0)
    inside_low = (
        float(np.mean(hz[inner] < top - max(0.35 * top, 2 * band))) if inner.sum() >= 10 else 0.0
    )
    if top_pts.shape[0] >= 30 and top > 0.3 * float(sides.min()):
        # seen from low down, a container shows only its rim at the top: no top face inside it
        t_centre, t_sides, t_yaw = footprint(top_pts[:, :2])
        core = float(np.mean(_in_rect(top_pts[:, :2], t_centre, t_sides, t_yaw, 0.6)))
        inside_low = max(inside_low, float(np.clip(1.0 - core / 0.2, 0.0, 1.0)))
    low_level = float("nan")
    low_flat = 0.0
    upper_sides = np.zeros(2)
    rgb = obs.rgb[y0:y1, x0:x1]
    lab = region_lab(rgb, crop)
    lab_low: FloatArray | None = None
    low = hz < top - max(0.006, 2 * band)
    if low.sum() >= 10 and (~low).sum() >= 3:
        low_level = _mode_z(hz[low])
        # the lower level's own points only: within the noise band of it and below the top
        # face (the tail of the top face's noise is no second level)
        on_low = low & (np.abs(hz - low_level) < max(0.003, band))
        low_flat = float(np.mean(on_low))
        up = hz > low_level + max(0.004, 2 * band)
        if up.sum() >= 3:
            upper_sides = np.sort(footprint(pts[up, :2])[1])[::-1]
        hz_crop = plane.height(obs.points[y0:y1, x0:x1])
        with np.errstate(invalid="ignore"):
            level = crop & (np.abs(hz_crop - low_level) < max(0.003, band))
        if level.sum() >= 5:
            lab_low = region_lab(rgb, level, bright_fraction=0.5)
    mask = np.zeros(obs.rgb.shape[:2], dtype=bool)
    mask[y0:y1, x0:x1] = crop
    return Region(
        mask=mask,
        box=box,
        points=pts_all,
        lab=lab,
        lab_low=lab_low,
        height=top,
        bottom=bottom,
        sides=np.sort(sides)[::-1],
        fill=fill,
        top_sides=top_sides,
        radius=float(radius),
        sphere_rms=float(rms),
        centre_height=centre_h,
        flat_top=flat_top,
        inside_low=inside_low,
        low_level=low_level,
        low_flat=low_flat,
        upper_sides=upper_sides,
        plane_z=plane.z_at(float(centre[0]), float(centre[1])),
        noise=plane.noise,
        elevation=elevation,
        sphere_centre=np.asarray(sc, dtype=np.float64),
        occluded=_occlusion(crop, box, robot, obs.rgb.shape[:2]),
    )


def _occlusion(
    crop: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    robot: NDArray[np.bool_] | None,
    shape: tuple[int, ...],
) -> float:
    """Share of the pixels just outside a region's outline (``crop`` within ``box``) that are
    the robot's (``robot``) or lie beyond an image of ``shape``."""
    x0, y0 = box[0], box[1]
    pad = np.pad(crop, 1).astype(np.uint8)
    ring = cv2.dilate(pad, np.ones((3, 3), np.uint8)).astype(bool) & ~pad.astype(bool)
    ys, xs = np.nonzero(ring)
    ys, xs = ys + (y0 - 1), xs + (x0 - 1)
    if ys.size == 0:
        return 0.0
    hidden = (ys < 0) | (ys >= shape[0]) | (xs < 0) | (xs >= shape[1])
    if robot is not None:
        inside = ~hidden
        hidden[inside] = robot[ys[inside], xs[inside]]
    return float(np.mean(hidden))


def _sideways_noise(noise: float, elevation: float) -> float:
    """One sigma (m) of the horizontal scatter of a frame's depth noise at ``elevation``
    (rad): the plane's residual ``noise`` (m, across the table) is ``noise / sin(e)`` along
    the ray, of which ``cos(e)`` lies sideways. 0 for exact depth."""
    if not noise > 0.0:
        return 0.0
    return float(noise / max(np.tan(max(elevation, 1e-3)), 1e-3))


def _elevation(obs: Observation, point: FloatArray) -> float:
    """Angle below the horizontal of the camera's ray to ``point`` (base frame), radians."""
    ray = np.asarray(point, dtype=np.float64) - np.asarray(obs.T_base_camera, np.float64)[:3, 3]
    return float(np.arctan2(-ray[2], max(float(np.hypot(ray[0], ray[1])), 1e-9)))


def _band(x: float, lo: float, hi: float, soft: float) -> float:
    """1 inside [lo, hi], falling linearly to 0 at ``soft`` beyond either end."""
    if not np.isfinite(x):
        return 0.0
    if lo <= x <= hi:
        return 1.0
    gap = lo - x if x < lo else x - hi
    return float(max(0.0, 1.0 - gap / soft))


def _sphere(r: Region, rel_rms: float) -> float:
    """How well the region's points fit a sphere (any radius) seen over a cap or more."""
    if not (np.isfinite(r.radius) and r.radius > 0):
        return 0.0
    rel = r.sphere_rms / r.radius
    rel_lim = rel_rms + 2.0 * r.noise / r.radius
    depth_ok = _band(r.height - r.bottom, 0.6 * r.radius, np.inf, 0.3 * r.radius)
    # its width seen across; where the robot or the image's edge hides part of its outline,
    # less of the width shows
    narrowest = 0.75 - 0.4 * r.occluded
    width_ok = _band(float(r.sides[0]) / (2.0 * r.radius), narrowest, 1.2, 0.25)
    # a sphere's top is a small cap: points within the noise band of the top are few, where
    # a box's flat top holds many of them
    band = max(0.004, 2.5 * r.noise)
    round_top = _band(r.flat_top, 0.0, max(0.35, 2.0 * band / r.radius), 0.15)
    return (
        _band(rel, 0.0, rel_lim, rel_lim) * depth_ok * width_ok * round_top * (1.0 - _container(r))
    )


def _bottom_hidden(r: Region) -> bool:
    """Seen steeply from above with little of its sides in view: where its bottom is, this
    view cannot tell (its lowest seen points are near its top)."""
    return r.elevation > np.radians(45.0) and r.height - r.bottom < 0.35 * r.height


def _resting(r: Region, *, hidden_ok: bool = True) -> float:
    """Standing on the plane: its lowest seen points near it.

    The steeper the view, the more of an object's lower part its own bulge hides (a third of
    its height seen from the side, most of it from straight above); a view from above that
    hides its sides neither confirms nor rules it out (0.75) unless ``hidden_ok`` is false
    (a container seen from above shows its floor, so a part of one that hides it is no
    whole container).
    """
    steep = float(np.clip((np.sin(r.elevation) - 0.5) / 0.5, 0.0, 1.0))
    hidden = (0.3 + 0.5 * steep) * r.height
    on = _band(r.bottom, -np.inf, max(0.01, 4.0 * r.noise, hidden), 0.01)
    return max(on, 0.75) if hidden_ok and _bottom_hidden(r) else on


def _box(r: Region) -> float:
    """A box of any size: flat top, rectangular footprint, upright sides."""
    # the top face spans the footprint (a part of it may be hidden by what stands near it)
    upright = _band(float(r.top_sides[1]) / max(float(r.sides[1]), 1e-6), 0.5, 1.5, 0.15)
    return (
        _band(r.flat_top, 0.08, 1.0, 0.08)
        * _band(r.fill, 0.75, 1.0, 0.1)
        * upright
        * (1.0 - _container(r))
    )


def _container(r: Region) -> float:
    """A rim with the inside lower than it."""
    return _band(r.inside_low, 0.3, 1.0, 0.15) * _band(r.fill, 0.75, 1.0, 0.15)


def _two_level(r: Region) -> float:
    """A smaller part standing centred on a broad flat level (a cap on a base, one colour)."""
    if not np.isfinite(r.low_level) or r.upper_sides[0] <= 0 or r.low_flat < 0.25:
        return 0.0
    ratio = float(np.prod(r.upper_sides)) / max(float(np.prod(r.sides)), 1e-9)
    return _band(ratio, 0.05, 0.6, 0.15) * _band(r.fill, 0.8, 1.0, 0.1)


def _size_fit(r: Region, kind: str, size: tuple[float, float, float]) -> float:
    """Agreement of the measured extents with a nominal size (+-35 %, then falling off)."""
    nominal = np.sort(np.asarray(size[:2], dtype=np.float64))[::-1]
    if kind in ("sphere", "zone"):
        d = 2.0 * r.radius if np.isfinite(r.radius) else float(r.sides[0])
        return _band(d / max(float(max(size)), 1e-6), 0.7, 1.4, 0.2)
    fit = 1.0
    for m, n in zip(r.sides, nominal, strict=True):
        fit *= _band(float(m) / max(float(n), 1e-6), 0.7, 1.4, 0.2)
    if kind in ("cube", "bin", "tomato", "rubbish") and size[2] > 0:
        fit *= _band(r.height / float(size[2]), 0.6, 1.6 if kind == "cube" else 1.4, 0.3)
    return fit


def kind_score(region: Region, kind: str, hint: ObjectDescription | None = None) -> float:
    """How well a region's fitted form fits an object ``kind``, in [0, 1].

    No kind carries a size: a cube is any box whose height is comparable with its sides, a
    sphere any good sphere fit. ``hint`` (a nominal description of the task's object) adds
    agreement with its size where it gives one.
    """
    r = region
    if kind == "cube":
        mean_side = float(np.mean(r.top_sides))
        stack_ok = r.height > 1.4 * mean_side and r.bottom > 0.5 * mean_side
        aspect = (r.height - r.bottom if stack_ok else r.height) / max(mean_side, 1e-6)
        layers = round(aspect)
        if layers >= 2 and abs(aspect - layers) < 0.25:
            aspect /= layers  # a stack of n blocks of one colour (split by height later)
        square = _band(float(r.top_sides[1]) / max(float(r.top_sides[0]), 1e-6), 0.5, 1.0, 0.25)
        score = _box(r) * square * _band(aspect, 0.55, 1.7, 0.35) * (1.0 - _two_level(r))
    elif kind == "sphere":
        score = _sphere(r, 0.06)
    elif kind == "zone":
        lift = r.centre_height - r.radius
        floating = _band(lift, max(0.5 * r.radius, 0.02), np.inf, 0.01)
        score = _sphere(r, 0.06) * floating
    elif kind == "tomato":
        lift = (r.centre_height - r.radius) / max(r.radius, 1e-6)
        score = _sphere(r, 0.1) * _band(lift, -np.inf, 0.4, 0.3) * _band(r.flat_top, 0.0, 0.3, 0.1)
    elif kind == "rubbish":
        # an item: resting, neither truly round nor hollow; box-like items are less likely
        tall = _band(r.height, max(0.01, 4.0 * r.noise), np.inf, 0.004)
        round_ = _sphere(r, 0.04)
        score = _resting(r) * tall * (1.0 - _container(r)) * (1.0 - round_) * (1.0 - 0.5 * _box(r))
    elif kind == "bin":
        score = _container(r) * _resting(r, hidden_ok=False)
    elif kind == "plate":
        flat = _band(r.height, -np.inf, max(0.006, 3.0 * r.noise), 0.004)
        score = flat * _band(r.fill, 0.8, 1.0, 0.1)
    elif kind == "button":  # the base, or a base and cap of one colour
        slab = _band(r.height / max(float(np.mean(r.sides)), 1e-6), 0.0, 0.6, 0.2)
        score = max(slab * _box(r), _two_level(r)) * _resting(r)
    else:
        raise InvalidInputError(f"Unknown object kind {kind!r}; known kinds: {', '.join(KINDS)}.")
    if hint is not None and hint.size is not None:
        fit = _size_fit(r, kind, hint.size)
        score *= fit
        if kind in ("rubbish", "tomato"):
            # an item of the described size standing on the plane, whatever its form
            score = max(score, 0.6 * fit * _resting(r) * (1.0 - _container(r)))
    return float(score)


_HINT_KINDS = {
    "container": "bin",
    "plate": "plate",
    "cube": "cube",
    "button": "button",
    "sphere": "sphere",
    "zone": "zone",
}
"""ObjectDescription kinds -> the detector's kinds (an ``"item"`` is named by its name)."""


def hint_for(query: Query, objects: tuple[ObjectDescription, ...]) -> ObjectDescription | None:
    """The task's nominal description that ``query`` names, if any (by kind and colour)."""
    best: ObjectDescription | None = None
    for desc in objects:
        try:
            named = parse_phrase(desc.name)
        except InvalidInputError:
            continue
        kind = _HINT_KINDS.get(desc.kind) or named.kind
        if kind != query.kind:
            continue
        color = normalize_color_word(desc.color) if desc.color else None
        if query.color is not None and color is not None and color != query.color:
            if best is None:
                best = desc  # same kind, other colour: its size still holds for the kind
            continue
        return desc
    return best


def frame_lighting(
    regions: list[Region], plane_colour: FloatArray | None, prefer: tuple[str, ...] = ()
) -> Lighting:
    """The light of a frame, fitted to its regions' colours and its plane's."""
    return frame_lightings(regions, plane_colour, prefer)[0]


def frame_lightings(
    regions: list[Region], plane_colour: FloatArray | None, prefer: tuple[str, ...] = ()
) -> tuple[Lighting, ...]:
    """The lights a frame fits about as well, best first
    (:func:`~hammr.perception.colors.plausible_lightings` of its regions and its plane)."""
    surfaces = [plane_colour] if plane_colour is not None else []
    return plausible_lightings([r.lab for r in regions], surfaces=surfaces, prefer=prefer)


class ColorDetector:
    """Detector of the embedded vocabulary by fitted form and colour under the scene's light.

    Args:
        min_score: lowest form score in [0, 1] a region needs to count as a kind.
        min_pixels: smallest region, pixels.

    Phrases must name a known kind (see :data:`hammr.perception.phrases.KIND_NOUNS`); others
    raise :class:`InvalidInputError`.
    """

    def __init__(self, *, min_score: float = 0.3, min_pixels: int = 20) -> None:
        if not 0.0 <= min_score <= 1.0:
            raise InvalidInputError("min_score must lie in [0, 1].")
        if min_pixels < 1:
            raise InvalidInputError("min_pixels must be a positive number of pixels.")
        self.min_score = float(min_score)
        self.min_pixels = int(min_pixels)

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        """Every region that fits one of the prompt's phrases, scored; see the module docs."""
        return self.detect_in(observation, prompt, FrameContext())

    def detect_in(
        self, observation: Observation, prompt: str, context: FrameContext
    ) -> list[Detection2D]:
        """As :meth:`detect`, with the frame's plane, robot mask and the task's descriptions."""
        queries = parse_prompt(prompt)
        for q in queries:
            if q.kind is None:
                raise InvalidInputError(
                    f"The colour detector does not know the object in {q.phrase!r}; name one "
                    f"of: {', '.join(KINDS)} (or use an open-vocabulary detector)."
                )
        plane = context.plane
        if plane is None:
            try:
                plane = fit_support_plane(observation, exclude=context.robot)
            except PerceptionError:
                return []
        flat = any(q.kind == "plate" for q in queries)
        prefer = tuple(
            c
            for d in context.objects
            if d.color
            for c in [normalize_color_word(d.color)] * max(1, d.count)
            if c is not None
        )
        pl = plane

        def frame() -> tuple[list[Region], tuple[Lighting, ...]]:
            regions = describe_regions(
                observation, plane=pl, robot=context.robot, min_pixels=self.min_pixels, flat=flat
            )
            return regions, frame_lightings(regions, plane_lab(observation, pl), prefer)

        # what every phrase shares, once per frame (hammr.perception.framecache)
        key = ("color_regions", _plane_key(plane), array_key(context.robot), self.min_pixels)
        regions, lights = memo(observation, (*key, flat, prefer), frame)
        out: list[Detection2D] = []
        for q in queries:
            out.extend(self._match(q, regions, lights, hint_for(q, context.objects), prefer))
        return out

    def _match(
        self,
        q: Query,
        regions: list[Region],
        lights: tuple[Lighting, ...],
        hint: ObjectDescription | None,
        prefer: tuple[str, ...],
    ) -> list[Detection2D]:
        assert q.kind is not None
        lighting, alternatives = lights[0], lights[1:]
        kind = q.kind
        scored = [(r, kind_score(r, kind, hint)) for r in regions]
        if kind == "button":
            scored = [(r, s * _has_cap(r, regions)) for r, s in scored]
        cands = [(r, s) for r, s in scored if s >= self.min_score]
        if kind in ("sphere", "zone"):
            cands = _one_per_sphere(cands)
        if not cands:
            return []
        labs = [self._lab_for(r, kind) for r, _ in cands]
        wanted = q.color
        if wanted is None and hint is not None and hint.color and kind != "zone":
            wanted = normalize_color_word(hint.color)
        if wanted is not None and kind != "zone":
            matches = match_color(
                wanted, labs, lighting=lighting, prefer=prefer, alternatives=alternatives
            )
            picked = [(cands[i][0], cands[i][1], labs[i], d) for i, d in matches]
        else:
            picked = [(r, s, labs[i], 0.0) for i, (r, s) in enumerate(cands)]
        dets = []
        for r, s, lab, dist in picked:
            mask, box = r.mask, r.box
            if kind == "button":
                mask, box = _join_caps(r, regions)
            elif kind == "bin":
                mask, box = _join_walls(r, regions)
            color: str | None = q.color or name_color(lab, lighting=lighting, prefer=prefer)[0]
            if kind == "zone":
                color = None  # translucent: its pixels show what lies behind it
            score = float(np.clip(s * np.exp(-dist / 40.0), 0.0, 1.0))
            dets.append(
                Detection2D(
                    phrase=q.phrase, box=box, score=score, mask=mask, color=color, kind=kind
                )
            )
        dets.sort(key=lambda d: -d.score)
        return dets

    @staticmethod
    def _lab_for(region: Region, kind: str) -> FloatArray:
        if kind == "button" and region.lab_low is not None and _two_level(region) > 0.5:
            return region.lab_low  # base and cap in one region: the base's colour
        return region.lab


def _one_per_sphere(cands: list[tuple[Region, float]]) -> list[tuple[Region, float]]:
    """Regions that fit one sphere are parts of one object (a translucent sphere parted by
    what shows through it, a highlight): the best-scored keeps them all, as one mask."""
    kept: list[tuple[Region, float]] = []
    for r, s in sorted(cands, key=lambda t: -t[1]):
        for i, (k, ks) in enumerate(kept):
            gap = float(np.linalg.norm(r.sphere_centre - k.sphere_centre))
            if gap < 0.5 * min(r.radius, k.radius):
                x0, y0, x1, y1 = k.box
                box = (min(x0, r.box[0]), min(y0, r.box[1]), max(x1, r.box[2]), max(y1, r.box[3]))
                kept[i] = (replace(k, mask=k.mask | r.mask, box=box), ks)
                break
        else:
            kept.append((r, s))
    return kept


def _join_walls(
    base: Region, regions: list[Region]
) -> tuple[NDArray[np.bool_], tuple[int, int, int, int]]:
    """A container's mask joined with the other parts of it that depth steps cut off (a
    wall in front of its inside): regions of its look whose footprint lies within its own,
    grown by a tenth of its size, and no taller than it."""
    lo = base.points[:, :2].min(axis=0)
    hi = base.points[:, :2].max(axis=0)
    grow = 0.1 * float(base.sides[0])
    w = np.array([0.6, 1.0, 1.0])
    mask = base.mask.copy()
    x0, y0, x1, y1 = base.box
    for r in regions:
        if r is base or r.height > base.height + max(0.01, 4.0 * base.noise):
            continue
        if float(np.linalg.norm((r.lab - base.lab) * w)) > 8.0:
            continue
        c = np.median(r.points[:, :2], axis=0)
        if np.all(c >= lo - grow) and np.all(c <= hi + grow):
            mask |= r.mask
            x0, y0 = min(x0, r.box[0]), min(y0, r.box[1])
            x1, y1 = max(x1, r.box[2]), max(y1, r.box[3])
    return mask, (x0, y0, x1, y1)


def _caps(base: Region, regions: list[Region]) -> list[Region]:
    """Regions standing centred on ``base`` with a smaller footprint (a button's cap)."""
    centre, sides, _ = footprint(base.points[:, :2])
    tol = max(0.006, 4.0 * base.noise)
    out = []
    for r in regions:
        if r is base or r.bottom < base.height - tol:
            continue
        if r.bottom > base.height + 3 * tol and not (
            _bottom_hidden(r) and r.height - base.height <= float(np.mean(r.sides))
        ):
            continue  # standing clear of the base (seen from above: no taller than wide)
        c = np.median(r.points[:, :2], axis=0)
        small = float(np.prod(r.sides)) <= 0.6 * float(np.prod(sides))
        if small and np.linalg.norm(c - centre) < 0.3 * float(sides.min()):
            out.append(r)
    return out


def _has_cap(base: Region, regions: list[Region]) -> float:
    return 1.0 if _two_level(base) > 0.5 or _caps(base, regions) else 0.0


def _join_caps(
    base: Region, regions: list[Region]
) -> tuple[NDArray[np.bool_], tuple[int, int, int, int]]:
    """A button base's mask joined with the regions standing on it (its cap)."""
    mask = base.mask.copy()
    x0, y0, x1, y1 = base.box
    for r in _caps(base, regions):
        mask |= r.mask
        x0, y0 = min(x0, r.box[0]), min(y0, r.box[1])
        x1, y1 = max(x1, r.box[2]), max(y1, r.box[3])
    return mask, (x0, y0, x1, y1)
