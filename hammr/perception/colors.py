"""CIELAB colour: conversion, the scene's lighting estimated from the scene, naming, matching.

Colour names are the vocabulary of :mod:`hammr.colors` (20 names and their nominal RGB). How a
material colour *looks* in an image depends on the light and the renderer, which hammr does not
know in advance; so no calibration is stored here. Instead :func:`estimate_lighting` fits, per
camera frame, a small model of the light to what that frame shows:

    pixel = encode(gain * material + offset)

with a per-channel ``gain`` (intensity and colour temperature), a neutral ``offset`` (ambient
light) and ``encode`` either the identity or the sRGB transfer curve (renderers differ). The
fit chooses the model under which the objects in view look most like colours of the vocabulary,
under weak priors (a neutral light of moderate intensity is the most likely) and one hard fact:
no surface in view (the support plane included) is brighter than white under that light. Names
are then taken under the fitted light; among near ties the colours the scene is known to hold
win (relative matching).

An object's colour is measured on its brightest pixels (its lit top face): per-pixel naming
fails under shading, so a region is summarised by the median CIELAB of its brightest 30 % of
pixels.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hammr.colors import COLOR_SYNONYMS, COLORS
from hammr.errors import InvalidInputError

__all__ = [
    "COLOR_SYNONYMS",
    "DEFAULT_LIGHTING",
    "Lighting",
    "color_distances",
    "estimate_lighting",
    "match_color",
    "name_color",
    "normalize_color_word",
    "reference_lab",
    "region_lab",
    "srgb_encode",
    "srgb_to_lab",
]

_NAMES: tuple[str, ...] = tuple(COLORS)
_MATERIALS = np.array([COLORS[n] for n in _NAMES], dtype=np.float64)

_D65 = np.array([0.95047, 1.0, 1.08883])
_RGB_TO_XYZ = np.array(
    [
        [0.4124564, 0.3575761, 0.1804375],
        [0.2126729, 0.7151522, 0.0721750],
        [0.0193339, 0.1191920, 0.9503041],
    ]
)


def _lab_unchecked(c: NDArray[np.float64]) -> NDArray[np.float64]:
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    xyz = lin @ _RGB_TO_XYZ.T / _D65
    eps = 216.0 / 24389.0
    kappa = 24389.0 / 27.0
    f = np.where(xyz > eps, np.cbrt(xyz), (kappa * xyz + 16.0) / 116.0)
    L = 116.0 * f[..., 1] - 16.0
    a = 500.0 * (f[..., 0] - f[..., 1])
    b = 200.0 * (f[..., 1] - f[..., 2])
    return np.stack([L, a, b], axis=-1)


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
    return _lab_unchecked(c)


def srgb_encode(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The sRGB transfer curve: linear light ``(..., 3)`` (clipped to [0, 1]) to sRGB values in
    [0, 1], as gamma-correct renderers write pixels."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


@dataclass(frozen=True)
class Lighting:
    """How a scene renders material colours: ``encode(gain * material + offset)``.

    Attributes:
        gain: ``(r, g, b)`` per-channel gain (light intensity and colour).
        offset: neutral ambient added to every channel, in [0, 1].
        encoding: ``"linear"`` (the pixel is the lit value) or ``"srgb"`` (the lit value is
            taken as linear light and sRGB-encoded, as gamma-correct renderers do).
        l_weight: how much lightness differences count when naming (shading moves L* more
            than hue).

    The default is the plain vocabulary (white light, no ambient): what a frame is named under
    when nothing better was estimated.
    """

    gain: tuple[float, float, float] = (1.0, 1.0, 1.0)
    offset: float = 0.0
    encoding: Literal["linear", "srgb"] = "linear"
    l_weight: float = 0.6

    def rendered(self, material_rgb: ArrayLike) -> NDArray[np.float64]:
        """sRGB in [0, 1] that material colours ``(..., 3)`` in [0, 1] render as."""
        c = np.asarray(material_rgb, dtype=np.float64)
        lit = c * np.asarray(self.gain) + self.offset
        if self.encoding == "srgb":
            return srgb_encode(lit)
        return np.asarray(np.clip(lit, 0.0, 1.0), dtype=np.float64)


DEFAULT_LIGHTING = Lighting()


def normalize_color_word(word: str) -> str | None:
    """The canonical colour name of ``word`` (``"grey"`` -> ``"gray"``), or ``None``."""
    w = word.strip().lower()
    w = COLOR_SYNONYMS.get(w, w)
    return w if w in COLORS else None


def _check_name(name: str) -> str:
    key = normalize_color_word(name)
    if key is None:
        raise InvalidInputError(f"Unknown colour {name!r}; use one of: {', '.join(COLORS)}.")
    return key


def reference_lab(name: str, lighting: Lighting = DEFAULT_LIGHTING) -> NDArray[np.float64]:
    """``(3,)`` CIELAB of colour ``name`` as rendered under ``lighting``."""
    return _lab_unchecked(lighting.rendered(COLORS[_check_name(name)]))


def _reference_table(lighting: Lighting) -> NDArray[np.float64]:
    return _lab_unchecked(lighting.rendered(_MATERIALS))


def color_distances(lab: ArrayLike, *, lighting: Lighting = DEFAULT_LIGHTING) -> dict[str, float]:
    """Weighted CIELAB distance from ``lab (3,)`` to every vocabulary colour under ``lighting``."""
    x = np.asarray(lab, dtype=np.float64)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise InvalidInputError("lab must be a finite (3,) CIELAB triple.")
    w = np.array([lighting.l_weight, 1.0, 1.0])
    d = np.sqrt((((x - _reference_table(lighting)) * w) ** 2).sum(axis=1))
    return {n: float(v) for n, v in zip(_NAMES, d, strict=True)}


def name_color(
    lab: ArrayLike,
    *,
    lighting: Lighting = DEFAULT_LIGHTING,
    prefer: Collection[str] = (),
    ambiguity: float = 6.0,
) -> tuple[str, float]:
    """Nearest vocabulary colour to ``lab (3,)`` under ``lighting``: ``(name, distance)``.

    ``prefer`` names the colours the scene is known to hold: one of them within ``ambiguity``
    of the nearest wins the near tie.
    """
    dist = color_distances(lab, lighting=lighting)
    name = min(dist, key=dist.__getitem__)
    if prefer and name not in prefer:
        options = [p for p in prefer if p in dist and dist[p] - dist[name] <= ambiguity]
        if options:
            name = min(options, key=dist.__getitem__)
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


# -- the lighting fit ---------------------------------------------------------------------------

_TEMPERATURES = np.linspace(-0.6, 0.6, 9)  # log(R/G) = -log(B/G) of the light's colour
_INTENSITIES = np.geomspace(0.25, 1.4, 11)
_OFFSETS = np.array([0.0, 0.03, 0.07, 0.12, 0.19, 0.27])
_ENCODINGS: tuple[Literal["linear", "srgb"], ...] = ("linear", "srgb")
_COST_CAP = 22.0  # an object that fits no colour (the table, an unnamed look) costs at most this


@lru_cache(maxsize=1)
def _hypotheses() -> tuple[list[Lighting], NDArray[np.float64], NDArray[np.float64], NDArray]:
    """Every candidate light, the vocabulary's LAB under each, white's and black's L*."""
    lights: list[Lighting] = []
    for enc in _ENCODINGS:
        for t in _TEMPERATURES:
            for k in _INTENSITIES:
                for o in _OFFSETS:
                    gain = (float(k * np.exp(t)), float(k), float(k * np.exp(-t)))
                    lights.append(Lighting(gain=gain, offset=float(o), encoding=enc))
    gains = np.array([h.gain for h in lights])[:, None, :]
    offs = np.array([h.offset for h in lights])[:, None, None]
    lit = _MATERIALS[None] * gains + offs
    srgb = np.array([h.encoding == "srgb" for h in lights])
    rendered = np.where(srgb[:, None, None], srgb_encode(lit), np.clip(lit, 0.0, 1.0))
    labs = _lab_unchecked(rendered)
    # priors: exposure puts white bright but unclipped (L* about 85), the light is near
    # neutral, the ambient weak; in LAB-distance units, weak beside a fit to several objects
    l_white = labs[:, _NAMES.index("white"), 0]
    l_black = labs[:, _NAMES.index("black"), 0]
    temp = np.log(gains[:, 0, 0] / gains[:, 0, 1])
    prior = (
        1.0 * ((l_white - 85.0) / 15.0) ** 2
        + 40.0 * temp**2
        + 0.3 * l_black
        + 30.0 * np.maximum(gains[:, 0, :].max(axis=1) + offs[:, 0, 0] - 1.05, 0.0)
        + np.where(srgb, 1.0, 0.0)
    )
    return lights, labs, prior, np.array([_NAMES.index("white"), _NAMES.index("black")])


def estimate_lighting(
    object_labs: Sequence[ArrayLike],
    *,
    surfaces: Sequence[ArrayLike] = (),
    prefer: Collection[str] = (),
) -> Lighting:
    """The light under which ``object_labs`` (CIELAB of the objects in view) look most like
    vocabulary colours (see the module docstring).

    ``surfaces`` are CIELAB colours of other surfaces in view (the support plane) that must
    not be brighter than white under the light; ``prefer`` names colours the scene is known to
    hold (their fit counts double). With no object, returns :data:`DEFAULT_LIGHTING`.
    """
    objs = np.array([np.asarray(x, dtype=np.float64) for x in object_labs]).reshape(-1, 3)
    objs = objs[np.all(np.isfinite(objs), axis=1)]
    if objs.shape[0] == 0:
        return DEFAULT_LIGHTING
    lights, labs, prior, (white, black) = _hypotheses()
    w = np.array([0.6, 1.0, 1.0])
    diff = (objs[None, :, None, :] - labs[:, None, :, :]) * w  # (H, N, 20, 3)
    dist = np.sqrt((diff**2).sum(axis=-1))
    best = dist.min(axis=2)  # (H, N)
    if prefer:
        idx = [_NAMES.index(p) for p in prefer if p in _NAMES]
        if idx:
            pref = dist[:, :, idx].min(axis=2)
            best = np.minimum(best, pref)
    cost = np.minimum(best, _COST_CAP).sum(axis=1)
    seen = np.concatenate(
        [objs, np.array([np.asarray(s, np.float64) for s in surfaces]).reshape(-1, 3)]
    )
    l_white = labs[:, white, 0][:, None]
    l_black = labs[:, black, 0][:, None]
    brighter = np.maximum(seen[None, :, 0] - l_white - 2.0, 0.0).max(axis=1)
    darker = np.maximum(l_black - seen[None, :, 0] - 2.0, 0.0).max(axis=1)
    total = cost + prior + 2.0 * brighter + 2.0 * darker
    return lights[int(np.argmin(total))]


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
    key = _check_name(color)
    arr = [np.asarray(x, dtype=np.float64) for x in labs]
    dists = [color_distances(x, lighting=lighting) for x in arr]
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
