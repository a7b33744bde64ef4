"""CIELAB colour: conversion, naming the 20 RLBench colours, matching a prompt's colour.

Rendered colours are taken as sRGB-encoded values (what an image file holds). An object's colour
is measured on its brightest pixels (its lit top face): per-pixel naming fails under shading, so a
region is summarised by the median CIELAB of its brightest 30 % of pixels, and that summary is
compared with the reference colours *as the scene's lighting renders them* (:class:`Lighting`).

Besides the 20 colours of :mod:`hammr.colors` the vocabulary holds "looks" of objects that have
no RLBench colour name: the tomato, the crumpled rubbish and the light-green target plane.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hammr.colors import COLOR_SYNONYMS, COLORS
from hammr.errors import InvalidInputError

__all__ = [
    "COLOR_SYNONYMS",
    "LOOKS",
    "Lighting",
    "color_distances",
    "match_color",
    "name_color",
    "normalize_color_word",
    "reference_lab",
    "region_lab",
    "srgb_to_lab",
]

LOOKS: dict[str, tuple[float, float, float]] = {
    "tomato": (1.0, 0.0, 0.0),
    "rubbish": (0.75, 0.75, 0.75),
    "plate": (0.5, 1.0, 0.5),
    "bin": (0.20, 0.22, 0.26),
}
"""Material colours (RGB in [0, 1]) of objects known by their look rather than a colour name:
a ripe tomato, crumpled silver paper, the light-green target plane, the dark bin."""

_D65 = np.array([0.95047, 1.0, 1.08883])
_RGB_TO_XYZ = np.array(
    [
        [0.4124564, 0.3575761, 0.1804375],
        [0.2126729, 0.7151522, 0.0721750],
        [0.0193339, 0.1191920, 0.9503041],
    ]
)


def srgb_to_lab(rgb: ArrayLike) -> NDArray[np.float64]:
    """CIELAB (D65) of sRGB colours ``(..., 3)``: uint8 in [0, 255] or floats in [0, 1].

    Returns ``(..., 3)`` with L* in [0, 100] and a*, b* signed (about -128..127).
    """
    arr = np.asarray(rgb)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidInputError("Colours must be an array of shape (..., 3).")
    if arr.dtype == np.uint8:
        c = arr.astype(np.float64) / 255.0
    else:
        c = arr.astype(np.float64)
        if not np.all(np.isfinite(c)) or c.min(initial=0.0) < 0.0 or c.max(initial=0.0) > 1.0:
            raise InvalidInputError("Float colours must be finite and lie in [0, 1].")
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    xyz = lin @ _RGB_TO_XYZ.T / _D65
    eps = 216.0 / 24389.0
    kappa = 24389.0 / 27.0
    f = np.where(xyz > eps, np.cbrt(xyz), (kappa * xyz + 16.0) / 116.0)
    L = 116.0 * f[..., 1] - 16.0
    a = 500.0 * (f[..., 0] - f[..., 1])
    b = 200.0 * (f[..., 1] - f[..., 2])
    return np.stack([L, a, b], axis=-1)


@dataclass(frozen=True)
class Lighting:
    """How the scene renders a material colour on an object's lit top face.

    A material colour ``c`` (linear RGB in [0, 1]) appears as the sRGB value
    ``clip(gain * c + offset, 0, 1)``. ``l_weight`` scales lightness differences when naming
    (shading moves L* more than hue). The defaults were measured on the simulated scenes' top
    faces of the 20 colours (front camera: gain 0.81, offset 0.00; overhead: 0.87, 0.02; wrist:
    0.87, 0.01).
    """

    gain: float = 0.85
    offset: float = 0.01
    l_weight: float = 0.6
    extra_looks: Mapping[str, tuple[float, float, float]] = field(
        default_factory=lambda: dict(LOOKS)
    )

    def rendered(self, material_rgb: ArrayLike) -> NDArray[np.float64]:
        """sRGB in [0, 1] that a material colour renders as on a lit top face."""
        c = np.asarray(material_rgb, dtype=np.float64)
        return np.asarray(np.clip(self.gain * c + self.offset, 0.0, 1.0), dtype=np.float64)


DEFAULT_LIGHTING = Lighting()


def normalize_color_word(word: str) -> str | None:
    """The canonical colour or look name of ``word`` (``"grey"`` -> ``"gray"``), or ``None``."""
    w = word.strip().lower()
    w = COLOR_SYNONYMS.get(w, w)
    if w in COLORS or w in LOOKS:
        return w
    return None


def reference_lab(name: str, lighting: Lighting = DEFAULT_LIGHTING) -> NDArray[np.float64]:
    """``(3,)`` CIELAB of colour or look ``name`` as rendered under ``lighting``."""
    key = normalize_color_word(name)
    if key is None or (key not in COLORS and key not in lighting.extra_looks):
        allowed = ", ".join([*COLORS, *lighting.extra_looks])
        raise InvalidInputError(f"Unknown colour {name!r}; use one of: {allowed}.")
    material = COLORS[key] if key in COLORS else lighting.extra_looks[key]
    return srgb_to_lab(lighting.rendered(material))


def _names(include_looks: bool, lighting: Lighting) -> list[str]:
    return [*COLORS, *lighting.extra_looks] if include_looks else list(COLORS)


def color_distances(
    lab: ArrayLike,
    *,
    include_looks: bool = False,
    lighting: Lighting = DEFAULT_LIGHTING,
) -> dict[str, float]:
    """Weighted CIELAB distance from ``lab (3,)`` to every reference colour (and look)."""
    x = np.asarray(lab, dtype=np.float64)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise InvalidInputError("lab must be a finite (3,) CIELAB triple.")
    w = np.array([lighting.l_weight, 1.0, 1.0])
    out: dict[str, float] = {}
    for name in _names(include_looks, lighting):
        d = (x - reference_lab(name, lighting)) * w
        out[name] = float(np.sqrt(d @ d))
    return out


def name_color(
    lab: ArrayLike, *, include_looks: bool = False, lighting: Lighting = DEFAULT_LIGHTING
) -> tuple[str, float]:
    """Nearest reference colour to ``lab (3,)``: ``(name, distance)``."""
    dist = color_distances(lab, include_looks=include_looks, lighting=lighting)
    name = min(dist, key=dist.__getitem__)
    return name, dist[name]


def region_lab(
    rgb: NDArray[np.uint8], mask: NDArray[np.bool_], *, bright_fraction: float = 0.3
) -> NDArray[np.float64]:
    """Median CIELAB of the brightest ``bright_fraction`` of the pixels under ``mask``.

    Raises :class:`InvalidInputError` when the mask is empty or shapes disagree.
    """
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InvalidInputError("rgb must be an (H, W, 3) uint8 image.")
    if mask.shape != rgb.shape[:2]:
        raise InvalidInputError("mask must have the image's (H, W) shape.")
    if not 0.0 < bright_fraction <= 1.0:
        raise InvalidInputError("bright_fraction must lie in (0, 1].")
    pixels = rgb[mask]
    if pixels.shape[0] == 0:
        raise InvalidInputError("mask selects no pixels; a colour needs at least one.")
    lab = srgb_to_lab(pixels)
    k = max(1, int(np.ceil(bright_fraction * lab.shape[0])))
    idx = np.argpartition(-lab[:, 0], k - 1)[:k] if k < lab.shape[0] else np.arange(lab.shape[0])
    return np.asarray(np.median(lab[idx], axis=0), dtype=np.float64)


def match_color(
    color: str,
    labs: Sequence[ArrayLike],
    *,
    tolerance: float = 8.0,
    ambiguity: float = 6.0,
    max_distance: float = 45.0,
    lighting: Lighting = DEFAULT_LIGHTING,
) -> list[tuple[int, float]]:
    """Which of the scene's objects (their ``labs``) carry the prompt's ``color``.

    Matching is relative to the scene, not naming in isolation: the objects whose nearest
    reference is ``color`` match. When none is, the object nearest to ``color`` matches if it
    is ambiguous between its own name and ``color`` (no more than ``ambiguity`` farther from
    ``color`` than from its own nearest reference, and within ``max_distance``), together with
    the objects that look like it (within ``tolerance`` of its CIELAB): lighting may shift a
    colour towards a neighbour (a dim white towards silver), and shifts all objects of that
    colour alike. A clearly different colour (a red block asked for as maroon) never matches.

    Returns:
        ``(index, distance to color)`` pairs, nearest first; empty when no object matches.
    """
    key = normalize_color_word(color)
    if key is None:
        allowed = ", ".join([*COLORS, *lighting.extra_looks])
        raise InvalidInputError(f"Unknown colour {color!r}; use one of: {allowed}.")
    include_looks = key in lighting.extra_looks
    arr = [np.asarray(x, dtype=np.float64) for x in labs]
    dists = [color_distances(x, include_looks=include_looks, lighting=lighting) for x in arr]
    if not dists:
        return []
    named = [min(d, key=d.__getitem__) for d in dists]
    exact = [(i, d[key]) for i, d in enumerate(dists) if named[i] == key]
    if exact:
        return sorted(exact, key=lambda t: t[1])
    best = min(range(len(dists)), key=lambda i: dists[i][key])
    own = dists[best][named[best]]
    if dists[best][key] > max_distance or dists[best][key] - own > ambiguity:
        return []
    w = np.array([lighting.l_weight, 1.0, 1.0])
    alike = [
        (i, dists[i][key])
        for i in range(len(dists))
        if named[i] == named[best] and float(np.linalg.norm((arr[i] - arr[best]) * w)) <= tolerance
    ]
    return sorted(alike, key=lambda t: t[1])
