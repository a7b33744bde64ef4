"""The embedded default detector: regions by depth and CIELAB colour, kinds by shape.

No weights, no network, one frame in ~10-20 ms on one CPU core. Steps:

1. the table top (:func:`~hammr.perception.surface.estimate_table_height`); pixels standing
   more than 4 mm above it are object pixels, and so are pixels on the table whose colour
   differs clearly from the table's (flat objects such as the target plane);
2. object pixels split into regions wherever neighbouring points jump by more than 1 cm in 3D
   (:mod:`hammr.perception.segment`), so objects that touch in the image but not in space part;
3. each region is described by its points (base frame) and its colour (median CIELAB of its
   brightest pixels, the lit top face), and scored against the shape of each object kind
   (cube, sphere, button, lift zone, rubbish, tomato, bin, plate) using nominal sizes;
4. a phrase's candidates are the regions of its kind; its colour word is matched against the
   candidates' colours relative to the scene (:func:`hammr.perception.colors.match_color`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.errors import InvalidInputError
from hammr.perception.colors import (
    DEFAULT_LIGHTING,
    Lighting,
    match_color,
    name_color,
    region_lab,
)
from hammr.perception.detector import Detection2D
from hammr.perception.localize import fit_sphere, footprint
from hammr.perception.localize import mode_height as _mode_z
from hammr.perception.phrases import KINDS, Query, parse_prompt
from hammr.perception.segment import depth_edges, label_regions
from hammr.perception.surface import estimate_table_height

__all__ = ["ColorDetector", "Region", "describe_regions", "kind_score"]

FloatArray = NDArray[np.float64]

_ABOVE = 0.004  # m above the table that counts as an object
_FLAT = 0.012  # m: flat objects (the plate) are lower than this
_TABLE_DELTA_E = 20.0  # colour difference from the table that marks a flat object


@dataclass(frozen=True, eq=False)
class Region:
    """One candidate object in one frame (base frame, metres).

    Attributes:
        mask: ``(H, W)`` bool pixels of the region.
        box: ``(x0, y0, x1, y1)`` pixel box.
        points: ``(N, 3)`` base-frame points of its pixels.
        lab: CIELAB of its brightest 30 % of pixels.
        lab_low: CIELAB of the pixels on its lower flat level (a button's base), or ``None``.
        height: top above the table; ``bottom``: its lowest points above the table.
        sides: footprint sides; ``fill``: convex-hull area over footprint area.
        radius, sphere_rms: least-squares sphere through its points (``nan`` when unfit).
        flat_top: fraction of points within 4 mm of the top.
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
    radius: float
    sphere_rms: float
    flat_top: float


def _table_lab8(obs: Observation, h: FloatArray) -> NDArray[np.uint8] | None:
    """OpenCV 8-bit CIELAB of the table (median of pixels at table height), or ``None``."""
    on_table = np.abs(h[::8, ::8]) < 0.002
    pix = obs.rgb[::8, ::8][on_table]
    if pix.shape[0] == 0:
        return None
    lab = cv2.cvtColor(pix.reshape(1, -1, 3), cv2.COLOR_RGB2LAB).reshape(-1, 3)
    return np.asarray(np.median(lab, axis=0), dtype=np.uint8)


def _flat_mask(obs: Observation, h: FloatArray) -> NDArray[np.bool_]:
    """Pixels at table height whose colour differs clearly from the table's."""
    ref = _table_lab8(obs, h)
    if ref is None:
        return np.zeros(h.shape, dtype=bool)
    lab = cv2.cvtColor(obs.rgb, cv2.COLOR_RGB2LAB)
    # L1 distance in OpenCV's 8-bit Lab (L scaled by 2.55): cheap and ample for "not table"
    diff = cv2.absdiff(lab, np.full_like(lab, 0) + ref).astype(np.uint16).sum(axis=2)
    with np.errstate(invalid="ignore"):
        near = np.abs(h) < _FLAT
    return np.asarray(near & (diff > _TABLE_DELTA_E * 1.5))


_MAX_POINTS = 1500  # descriptors use at most this many points per region


def describe_regions(
    observation: Observation,
    *,
    table_z: float | None = None,
    min_pixels: int = 20,
    max_jump: float = 0.01,
    flat: bool = True,
) -> list[Region]:
    """Split a frame into candidate object regions (steps 1-3 of the module docstring).

    ``flat=False`` skips flat objects (those that stand less than 4 mm above the table and
    differ from it only by colour), which saves a colour pass over the whole image.
    """
    obs = observation
    if obs.points.shape != (*obs.rgb.shape[:2], 3):
        raise InvalidInputError("observation.points must be (H, W, 3) like its image.")
    tz = estimate_table_height(obs) if table_z is None else float(table_z)
    h = np.asarray(obs.points[..., 2], dtype=np.float64) - tz
    with np.errstate(invalid="ignore"):
        above = h > _ABOVE
    fg = (above | _flat_mask(obs, h)) if flat else above
    fg &= ~depth_edges(obs.depth, max_jump)
    labels, kept = label_regions(fg, min_pixels=min_pixels)
    regions: list[Region] = []
    for lab_id, box in kept:
        x0, y0, x1, y1 = box
        crop = labels[y0:y1, x0:x1] == lab_id
        region = _describe(obs, crop, box, tz)
        if region is not None and _fits_some_kind(region):
            regions.append(region)
            continue
        # fits nothing: perhaps objects touching in 3D (a block against the robot); part them
        # where the colour changes
        sub_labels, sub_kept = label_regions(
            crop & ~_color_edges(obs.rgb[y0:y1, x0:x1]), min_pixels=min_pixels
        )
        for sub_id, (sx0, sy0, sx1, sy1) in sub_kept:
            sub_box = (x0 + sx0, y0 + sy0, x0 + sx1, y0 + sy1)
            sub_crop = sub_labels[sy0:sy1, sx0:sx1] == sub_id
            sub = _describe(obs, sub_crop, sub_box, tz)
            if sub is not None and _fits_some_kind(sub):
                regions.append(sub)
    return regions


def _fits_some_kind(region: Region, min_score: float = 0.3) -> bool:
    return any(kind_score(region, k) >= min_score for k in KINDS)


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


def _describe(
    obs: Observation,
    crop: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    table_z: float,
) -> Region | None:
    x0, y0, x1, y1 = box
    pts_all = np.asarray(obs.points[y0:y1, x0:x1][crop], dtype=np.float64)
    pts_all = pts_all[np.isfinite(pts_all[:, 2])]
    if pts_all.shape[0] < 10:
        return None
    step = max(1, pts_all.shape[0] // _MAX_POINTS)
    pts = pts_all[::step]
    hz = pts[:, 2] - table_z
    top = float(np.percentile(hz, 99.0))
    bottom = float(np.percentile(hz, 2.0))
    _, sides, _ = footprint(pts[:, :2])
    if sides.max() > 0.4 or top > 0.7:
        return None  # larger than anything the vocabulary names (the robot, mostly)
    hull = cv2.convexHull(np.ascontiguousarray(pts[:, :2] * 1000.0, dtype=np.float32))
    rect_area = float(sides[0] * sides[1]) * 1e6
    fill = float(cv2.contourArea(hull)) / rect_area if rect_area > 0 else 0.0
    try:
        _, radius, rms = fit_sphere(pts)
    except Exception:
        radius, rms = float("nan"), float("nan")
    flat_top = float(np.mean(hz > top - 0.004))
    rgb = obs.rgb[y0:y1, x0:x1]
    lab = region_lab(rgb, crop)
    lab_low: FloatArray | None = None
    hz_crop = obs.points[y0:y1, x0:x1, 2] - table_z
    with np.errstate(invalid="ignore"):
        low = crop & (hz_crop < top - 0.006)
    if low.sum() >= 10:
        low_top = _mode_z(np.asarray(hz_crop[low], dtype=np.float64))  # the base's top face
        with np.errstate(invalid="ignore"):
            level = low & (np.abs(hz_crop - low_top) < 0.003)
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
        radius=float(radius),
        sphere_rms=float(rms),
        flat_top=flat_top,
    )


def _band(x: float, lo: float, hi: float, soft: float) -> float:
    """1 inside [lo, hi], falling linearly to 0 at ``soft`` beyond either end."""
    if not np.isfinite(x):
        return 0.0
    if lo <= x <= hi:
        return 1.0
    gap = lo - x if x < lo else x - hi
    return float(max(0.0, 1.0 - gap / soft))


def _sphere_fit_ok(r: Region, lo: float, hi: float, rel_rms: float) -> float:
    rel = r.sphere_rms / r.radius if r.radius > 0 else float("inf")
    depth_ok = _band(r.height - r.bottom, 0.6 * r.radius, 3.0, 0.3 * r.radius)  # not a flat patch
    return _band(r.radius, lo, hi, 0.004) * _band(rel, 0.0, rel_rms, rel_rms) * depth_ok


def kind_score(region: Region, kind: str) -> float:
    """How well a region's shape fits an object ``kind``, in [0, 1] (nominal sizes, metres).

    Views from above see only top faces, so standing on the table is judged by the top's
    height (a block's top is a multiple of its edge above the table), not by seen bottoms.
    """
    r = region
    big, small = float(r.sides[0]), float(r.sides[1])
    if kind == "cube":
        levels = round(r.height / 0.05)
        stack_ok = 1 <= levels <= 4 and abs(r.height - 0.05 * levels) < 0.01
        return (
            float(stack_ok)
            * _band(big, 0.035, 0.075, 0.02)
            * _band(small, 0.025, 0.075, 0.02)
            * _band(r.flat_top, 0.08, 1.0, 0.08)
            * _band(r.fill, 0.8, 1.0, 0.1)
        )
    if kind == "sphere":
        return _sphere_fit_ok(r, 0.02, 0.03, 0.06)
    if kind == "zone":
        return _sphere_fit_ok(r, 0.034, 0.05, 0.06)
    if kind == "tomato":
        return (
            _sphere_fit_ok(r, 0.028, 0.045, 0.08)
            * _band(r.height, 0.055, 0.09, 0.015)
            * _band(r.flat_top, 0.0, 0.25, 0.1)
        )
    if kind == "rubbish":
        return (
            _band(r.height, 0.02, 0.045, 0.006)
            * _band(r.bottom, -0.01, 0.025, 0.01)
            * _band(big, 0.06, 0.13, 0.02)
            * _band(small, 0.04, 0.11, 0.02)
        )
    if kind == "bin":
        return (
            _band(r.height, 0.15, 0.23, 0.03)
            * _band(big, 0.17, 0.3, 0.04)
            * _band(small, 0.15, 0.3, 0.04)
            * _band(r.fill, 0.85, 1.0, 0.1)
        )
    if kind == "plate":
        return (
            _band(r.height, -0.01, _FLAT, 0.004)
            * _band(big, 0.06, 0.095, 0.02)
            * _band(small, 0.05, 0.095, 0.02)
        )
    if kind == "button":  # the base; its cap is joined to it after matching
        return (
            _band(r.height, 0.012, 0.06, 0.006)
            * _band(r.bottom, -0.01, 0.02, 0.01)
            * _band(big, 0.085, 0.15, 0.02)
            * _band(small, 0.07, 0.15, 0.02)
        )
    raise InvalidInputError(f"Unknown object kind {kind!r}; known kinds: {', '.join(KINDS)}.")


class ColorDetector:
    """Detector of the embedded vocabulary by depth regions, shape and CIELAB colour.

    Args:
        lighting: how the scene renders colours (:class:`hammr.perception.colors.Lighting`).
        min_score: lowest shape score in [0, 1] a region needs to count as a kind.
        min_pixels: smallest region, pixels.

    Phrases must name a known kind (see :data:`hammr.perception.phrases.KIND_NOUNS`); others
    raise :class:`InvalidInputError`.
    """

    def __init__(
        self,
        *,
        lighting: Lighting = DEFAULT_LIGHTING,
        min_score: float = 0.3,
        min_pixels: int = 20,
    ) -> None:
        if not 0.0 <= min_score <= 1.0:
            raise InvalidInputError("min_score must lie in [0, 1].")
        if min_pixels < 1:
            raise InvalidInputError("min_pixels must be a positive number of pixels.")
        self.lighting = lighting
        self.min_score = float(min_score)
        self.min_pixels = int(min_pixels)

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        """Every region that fits one of the prompt's phrases, scored; see the module docs."""
        queries = parse_prompt(prompt)
        for q in queries:
            if q.kind is None:
                raise InvalidInputError(
                    f"The colour detector does not know the object in {q.phrase!r}; name one "
                    f"of: {', '.join(KINDS)} (or use an open-vocabulary detector)."
                )
        flat = any(q.kind == "plate" for q in queries)
        regions = describe_regions(observation, min_pixels=self.min_pixels, flat=flat)
        out: list[Detection2D] = []
        for q in queries:
            out.extend(self._match(q, regions))
        return out

    def _match(self, q: Query, regions: list[Region]) -> list[Detection2D]:
        assert q.kind is not None
        kind = q.kind
        scored = [(r, kind_score(r, kind)) for r in regions]
        cands = [(r, s) for r, s in scored if s >= self.min_score]
        if not cands:
            return []
        labs = [self._lab_for(r, kind) for r, _ in cands]
        look = {"tomato": "tomato", "rubbish": "rubbish", "plate": "plate", "bin": "bin"}
        wanted = q.color if q.color is not None else look.get(kind)
        if wanted is not None and kind != "zone":
            matches = match_color(wanted, labs, lighting=self.lighting)
            picked = [(cands[i][0], cands[i][1], labs[i], d) for i, d in matches]
        else:
            picked = [(r, s, labs[i], 0.0) for i, (r, s) in enumerate(cands)]
        dets = []
        for r, s, lab, dist in picked:
            mask, box = r.mask, r.box
            if kind == "button":
                mask, box = _join_caps(r, regions)
            # a colour word that matched is confirmed; otherwise report the measured name
            color: str | None = q.color or name_color(lab, lighting=self.lighting)[0]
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
        if kind == "button" and region.lab_low is not None and region.height > 0.03:
            return region.lab_low  # base and cap in one region: the base's colour
        return region.lab


def _join_caps(
    base: Region, regions: list[Region]
) -> tuple[NDArray[np.bool_], tuple[int, int, int, int]]:
    """A button base's mask joined with the regions standing on it (its cap)."""
    centre, sides, _ = footprint(base.points[:, :2])
    mask = base.mask.copy()
    x0, y0, x1, y1 = base.box
    for r in regions:
        if r is base or r.bottom < base.height - 0.004 or r.height > base.height + 0.06:
            continue
        c = np.median(r.points[:, :2], axis=0)
        if np.linalg.norm(c - centre) < 0.5 * float(sides.min()):
            mask |= r.mask
            x0, y0 = min(x0, r.box[0]), min(y0, r.box[1])
            x1, y1 = max(x1, r.box[2]), max(y1, r.box[3])
    return mask, (x0, y0, x1, y1)
